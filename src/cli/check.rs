use std::path::PathBuf;

use myoflow_engine::Plan;

/// Validates every graph, reporting all errors before failing.
pub fn check(graphs: &[PathBuf]) -> anyhow::Result<()> {
    let mut failed = 0;
    for path in graphs {
        // A registry per graph: plugins one graph loads are not visible to the next.
        let mut registry = super::registry();
        let loaded = super::load_with_plugins(path, &mut registry).map(|(g, _plugins)| g);
        match loaded.and_then(|g| Ok(Plan::from_graph(&g).map(|p| (g, p))?)) {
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
