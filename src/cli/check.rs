use std::path::PathBuf;

use myoflow_engine::{Plan, Runtime};

/// Validates every graph, reporting all errors before failing. Beyond the graph itself, every component is
/// built (and dropped, never started), so what only construction can tell — a cutoff above the Nyquist
/// frequency of the component's rate, a missing data or model file — is caught here too.
pub fn check(graphs: &[PathBuf]) -> anyhow::Result<()> {
    let mut failed = 0;
    for path in graphs {
        // A registry per graph: plugins one graph loads are not visible to the next.
        let mut registry = super::registry();
        let loaded = super::load_with_plugins(path, &mut registry).map(|(g, _plugins)| g);
        let checked = loaded.and_then(|g| {
            let p = Plan::from_graph(&g)?;
            Runtime::build(&g, &p, &registry, None).map_err(|e| anyhow::anyhow!("{e}"))?;
            Ok((g, p))
        });
        match checked {
            Ok((g, p)) => println!(
                "{}: ok ({} components, {} links, {} scheduler thread{})",
                path.display(),
                g.components.len(),
                g.links.len(),
                p.groups.len(),
                if p.groups.len() == 1 { "" } else { "s" }
            ),
            Err(e) => {
                failed += 1;
                eprintln!("{e}");
            }
        }
    }
    if failed > 0 {
        anyhow::bail!("{failed} of {} graph(s) failed validation", graphs.len());
    }
    Ok(())
}
