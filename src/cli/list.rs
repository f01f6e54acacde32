pub fn list(plugins: &super::PluginArgs) -> anyhow::Result<()> {
    let (registry, _loaded) = super::registry_with(plugins)?;
    for k in registry.kinds() {
        if k.origin == "built-in" {
            println!("{:<30} {}", k.kind, k.doc);
        } else {
            println!("{:<30} {}  [{}]", k.kind, k.doc, k.origin);
        }
    }
    Ok(())
}
