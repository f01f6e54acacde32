//! `python.component` in a myoflow built without Python: refuses, naming the build that has it.

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, StepContext,
};

/// Stands in for `python.component` when myoflow was built without the `python` feature: any graph
/// using it is refused when it loads, with the command that builds a myoflow that runs it.
pub struct Unavailable;

/// Accepts any params (they are the real kind's, unread here).
#[derive(serde::Deserialize, schemars::JsonSchema)]
pub struct AnyParams {}

impl ComponentKind for Unavailable {
    type Params = AnyParams;
    type Ports = ();
    const KIND: &'static str = super::KIND;
    const DOC: &'static str =
        "A component written in Python (needs myoflow built with `--features python`).";

    fn declare(_: &AnyParams, _: &mut DeclareContext<'_>) -> Result<(), BuildError> {
        Err(BuildError::Invalid(
            "this myoflow was built without Python: build it with `cargo build --release --features \
             python` (with the virtual environment the component's packages are in active; see the \
             README's Python section)"
                .into(),
        ))
    }

    fn build(_: &AnyParams, _: (), _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Unavailable)
    }
}

impl Component for Unavailable {
    fn step(&mut self, _: &mut StepContext<'_>) -> Result<(), ComponentError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use myoflow_engine::{Harness, Rate};

    #[test]
    fn a_graph_using_python_is_refused_with_the_build_that_runs_it() {
        let err = Harness::from_toml::<Unavailable>(
            "file = \"envelope.py\"\nclass = \"Envelope\"\nparams = { order = 2 }",
            Rate::hz(200).unwrap(),
        )
        .err()
        .unwrap()
        .to_string();
        assert!(
            err.starts_with("this myoflow was built without Python: build it with `cargo build --release --features python`"),
            "{err}"
        );
    }
}
