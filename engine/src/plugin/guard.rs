//! The plugin side of the panic boundary.
//!
//! Everything here runs in the copy of the engine compiled *into a plugin library*: the generic
//! functions are instantiated by the plugin's `Registry::register::<K>()`, and the static is the
//! plugin's own. A panic in plugin code is caught here with the plugin's runtime, then raised again
//! with the host's (through [`HostHooks::raise_panic`]), which the host's executor can catch.

use std::any::Any;
use std::mem::ManuallyDrop;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

use super::declaration::HostHooks;
use crate::component::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, StartContext, StepContext,
};
use crate::port::Ports;
use crate::registry::{parse_params, KindError};

/// The host's re-raise function; set when the host calls this library's register function.
static HOST_RAISE: OnceLock<fn(String) -> !> = OnceLock::new();

pub(super) fn set_host(host: &HostHooks) {
    let _ = HOST_RAISE.set(host.raise_panic);
}

/// True in the copy of the engine inside a plugin library that a host has registered.
pub(crate) fn inside_plugin() -> bool {
    HOST_RAISE.get().is_some()
}

/// The host's [`HostHooks::raise_panic`]: raises `message` in the host's runtime, without running the
/// panic hook again (the plugin's hook already printed where the panic happened).
pub(super) fn raise_in_host(message: String) -> ! {
    resume_unwind(Box::new(message))
}

pub(super) fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic with a non-text payload".into()
    }
}

/// Runs `f`; a panic is caught here and raised again in the host.
fn contain<R>(f: impl FnOnce() -> R) -> R {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => match HOST_RAISE.get() {
            Some(raise) => {
                let message = panic_message(&*payload);
                // The payload was allocated by this library's runtime; free it here.
                drop(payload);
                raise(message)
            }
            None => resume_unwind(payload),
        },
    }
}

/// A plugin component behind the panic boundary.
struct Guarded<K: Component> {
    inner: ManuallyDrop<K>,
}

impl<K: Component> Component for Guarded<K> {
    fn start(&mut self, ctx: &mut StartContext<'_>) -> Result<(), ComponentError> {
        contain(|| self.inner.start(ctx))
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        contain(|| self.inner.step(ctx))
    }
    fn stop(&mut self) -> Result<(), ComponentError> {
        contain(|| self.inner.stop())
    }
}

impl<K: Component> Drop for Guarded<K> {
    fn drop(&mut self) {
        // A panic in the component's `drop` must not cross into the host, and raising it there from a
        // destructor could abort; it is dropped here (the plugin's panic hook has reported it).
        // SAFETY: `inner` is dropped exactly once, here, and never used again.
        let _ = catch_unwind(AssertUnwindSafe(|| unsafe {
            ManuallyDrop::drop(&mut self.inner)
        }));
    }
}

fn panicked(while_doing: &str, payload: Box<dyn Any + Send>) -> KindError {
    let message = panic_message(&*payload);
    KindError::Build(BuildError::Invalid(format!(
        "the plugin panicked while {while_doing}: {message}"
    )))
}

/// `Registry`'s ports function for kind `K` inside a plugin.
pub(crate) fn guarded_ports<K: ComponentKind>(params: &toml::Table) -> Result<Ports, KindError> {
    catch_unwind(AssertUnwindSafe(|| -> Result<Ports, KindError> {
        let p: K::Params = parse_params(params)?;
        Ok(K::ports(&p)?)
    }))
    .unwrap_or_else(|payload| Err(panicked("declaring its ports", payload)))
}

/// `Registry`'s build function for kind `K` inside a plugin: the component comes back guarded.
pub(crate) fn guarded_build<K: ComponentKind>(
    params: &toml::Table,
    env: &BuildEnv,
) -> Result<Box<dyn Component>, KindError> {
    let built = catch_unwind(AssertUnwindSafe(|| -> Result<K, KindError> {
        let p: K::Params = parse_params(params)?;
        Ok(K::build(p, env)?)
    }));
    match built {
        Ok(Ok(component)) => Ok(Box::new(Guarded {
            inner: ManuallyDrop::new(component),
        })),
        Ok(Err(e)) => Err(e),
        Err(payload) => Err(panicked("building the component", payload)),
    }
}
