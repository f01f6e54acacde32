pub fn list() -> anyhow::Result<()> {
    let registry = super::registry();
    for k in registry.kinds() {
        println!("{:<30} {}", k.kind, k.doc);
    }
    Ok(())
}
