//! `myoflow list`: the component kinds available.

use myoflow_engine::runtime::text_table;
use serde_json::json;

pub fn list(plugins: &super::PluginArgs, as_json: bool) -> anyhow::Result<()> {
    let (registry, _loaded) = super::registry_with(plugins)?;
    let kinds: Vec<_> = registry.kinds().collect();
    if as_json {
        let list: Vec<_> = kinds
            .iter()
            .map(|k| json!({ "kind": k.kind, "doc": k.doc, "origin": k.origin }))
            .collect();
        super::json::print(&json!(list));
        return Ok(());
    }
    let rows = kinds.iter().map(|k| {
        let origin = if k.origin == "built-in" {
            String::new()
        } else {
            format!("[{}]", k.origin)
        };
        vec![k.kind.to_string(), k.doc.to_string(), origin]
    });
    print!("{}", text_table(&["kind", "what it does", "from"], rows, 3));
    Ok(())
}
