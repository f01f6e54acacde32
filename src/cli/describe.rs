use myoflow_engine::KindEntry;
use serde_json::Value;

pub fn describe(kind: &str, plugins: &super::PluginArgs, as_json: bool) -> anyhow::Result<()> {
    let (registry, _loaded) = super::registry_with(plugins)?;
    let Some(entry) = registry.get(kind) else {
        let similar = registry.similar(kind);
        let hint = if similar.is_empty() {
            String::new()
        } else {
            format!(" (did you mean {}?)", similar.join(", "))
        };
        anyhow::bail!("unknown kind `{kind}`{hint}; `myoflow list` shows the kinds available");
    };
    if as_json {
        super::json::print(&describe_json(entry));
    } else {
        print!("{}", describe_entry(entry));
    }
    Ok(())
}

/// What `describe --json` prints: the kind, its params' JSON Schema and its ports with default
/// params (null when they depend on required params).
fn describe_json(entry: &std::sync::Arc<KindEntry>) -> Value {
    let ports = entry.default_ports().map(|ports| {
        let inputs: Vec<Value> = ports
            .inputs
            .iter()
            .map(|i| {
                serde_json::json!({
                    "name": i.name, "type": i.ty.to_string(), "doc": i.doc, "required": i.required,
                    "window": i.mode == myoflow_engine::InputMode::Window,
                })
            })
            .collect();
        let outputs: Vec<Value> = ports
            .outputs
            .iter()
            .map(|o| {
                serde_json::json!({
                    "name": o.name, "type": o.ty.to_string(), "doc": o.doc,
                    "channels": o.channels, "unit": o.unit,
                })
            })
            .collect();
        serde_json::json!({ "inputs": inputs, "outputs": outputs })
    });
    serde_json::json!({
        "kind": entry.kind, "origin": entry.origin, "doc": entry.doc,
        "params": entry.params_schema, "ports": ports,
    })
}

/// The text `myoflow describe` prints for one kind.
pub fn describe_entry(entry: &std::sync::Arc<KindEntry>) -> String {
    let mut s = format!(
        "{}  ({})\n  {}\n\nparams:\n",
        entry.kind, entry.origin, entry.doc
    );
    let schema = &entry.params_schema;
    let props = schema.get("properties").and_then(Value::as_object);
    let required: Vec<&str> = schema
        .get("required")
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    match props {
        Some(props) if !props.is_empty() => {
            for (name, p) in props {
                let ty = type_of(p, schema);
                let default = match p.get("default") {
                    Some(d) => format!("default {d}"),
                    None if required.contains(&name.as_str()) => "required".into(),
                    None => "optional".into(),
                };
                let doc = p
                    .get("description")
                    .and_then(Value::as_str)
                    .unwrap_or("")
                    .replace('\n', " ");
                s += &format!("  {name:<18} {ty:<20} {default:<22} {doc}\n");
            }
        }
        _ => s += "  (none)\n",
    }
    match entry.default_ports() {
        Some(ports) => {
            s += "\nports (with default params, at 1 kHz):\n";
            for i in &ports.inputs {
                let opt = if i.required { "" } else { ", optional" };
                let mode = if i.mode == myoflow_engine::InputMode::Window {
                    ", window"
                } else {
                    ""
                };
                s += &format!(
                    "  in   {:<14} {:<10} {}{}{}\n",
                    i.name,
                    i.ty.to_string(),
                    i.doc,
                    opt,
                    mode
                );
            }
            for o in &ports.outputs {
                s += &format!("  out  {:<14} {:<10} {}\n", o.name, o.ty.to_string(), o.doc);
                if !o.channels.is_empty() {
                    s += &format!("       {:<14} channels: {}\n", "", o.channels.join(", "));
                }
            }
        }
        None => s += "\nports: depend on the required params\n",
    }
    s
}

/// A short type name from a JSON schema property: `number`, `integer|null`, `low|high`, `number|array`.
fn type_of(p: &Value, root: &Value) -> String {
    if let Some(r) = p.get("$ref").and_then(Value::as_str) {
        let name = r.rsplit('/').next().unwrap_or(r);
        return match root.get("$defs").and_then(|d| d.get(name)) {
            Some(def) => type_of(def, root),
            None => name.to_string(),
        };
    }
    if let Some(e) = p.get("enum").and_then(Value::as_array) {
        return e
            .iter()
            .map(|v| v.as_str().map_or_else(|| v.to_string(), String::from))
            .collect::<Vec<_>>()
            .join("|");
    }
    if let Some(c) = p.get("const") {
        return c.as_str().map_or_else(|| c.to_string(), String::from);
    }
    for key in ["anyOf", "oneOf"] {
        if let Some(variants) = p.get(key).and_then(Value::as_array) {
            let mut names: Vec<String> = Vec::new();
            for v in variants {
                let t = type_of(v, root);
                if !names.contains(&t) {
                    names.push(t);
                }
            }
            return names.join("|");
        }
    }
    match p.get("type") {
        Some(Value::String(t)) => t.clone(),
        Some(Value::Array(ts)) => ts
            .iter()
            .filter_map(Value::as_str)
            .collect::<Vec<_>>()
            .join("|"),
        _ => "value".into(),
    }
}
