//! The FMI 2.0 C API (Model Exchange and Co-Simulation) over [`Instance`].
//!
//! Every entry point runs inside [`std::panic::catch_unwind`]: a panic (always a bug) is
//! logged and returned as `fmi2Error`, never unwound into the importer. Errors are logged
//! through the importer's logger with the text of [`FmuError`], which is the CLI's text for
//! the same model error.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use crate::bundle;
use crate::instance::Instance;
use crate::FmuError;

pub type Component = *mut c_void;
pub type Status = c_int;
pub const OK: Status = 0;
pub const ERROR: Status = 3;

pub type Logger = unsafe extern "C" fn(
    env: *mut c_void,
    instance: *const c_char,
    status: Status,
    category: *const c_char,
    message: *const c_char,
    ...
);

#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    pub component_environment: *mut c_void,
}

#[repr(C)]
pub struct EventInfo {
    pub new_discrete_states_needed: c_int,
    pub terminate_simulation: c_int,
    pub nominals_of_continuous_states_changed: c_int,
    pub values_of_continuous_states_changed: c_int,
    pub next_event_time_defined: c_int,
    pub next_event_time: f64,
}

/// What `fmi2Component` points to.
struct Fmu {
    inst: Instance,
    name: CString,
    logger: Option<Logger>,
    env: *mut c_void,
    resources: PathBuf,
    guid: String,
}

/// Send one message to the importer's logger. The standard makes the message a printf
/// format, so `%` is doubled.
fn log_to(
    logger: Option<Logger>,
    env: *mut c_void,
    name: &CStr,
    status: Status,
    category: &str,
    text: &str,
) {
    let Some(log) = logger else { return };
    let msg = CString::new(text.replace('%', "%%").replace('\0', " ")).unwrap_or_default();
    let cat = CString::new(category).unwrap_or_default();
    // SAFETY: the importer gave this function for exactly this use; the strings live across
    // the call.
    unsafe { log(env, name.as_ptr(), status, cat.as_ptr(), msg.as_ptr()) };
}

impl Fmu {
    fn log(&self, status: Status, category: &str, text: &str) {
        log_to(self.logger, self.env, &self.name, status, category, text);
    }
}

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    let what = p
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    format!("internal error (a bug in Kirchhoff; please report it): {what}")
}

/// Run an entry point on an instance: errors and panics logged and turned into
/// `fmi2Error`. `fatal_on_error`: the call changes the instance's state, which an error
/// leaves undefined, so later calls are refused until `fmi2Reset`.
fn guarded(
    c: Component,
    fatal_on_error: bool,
    f: impl FnOnce(&mut Fmu) -> Result<Status, FmuError>,
) -> Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: a non-null component is one fmi2Instantiate returned and fmi2FreeInstance has
    // not freed (the importer's side of the contract).
    let fmu = unsafe { &mut *(c as *mut Fmu) };
    match catch_unwind(AssertUnwindSafe(|| f(fmu))) {
        Ok(Ok(s)) => s,
        Ok(Err(e)) => {
            fmu.log(ERROR, "logStatusError", &e.to_string());
            if fatal_on_error {
                fmu.inst.fail();
            }
            ERROR
        }
        Err(p) => {
            fmu.log(ERROR, "logStatusError", &panic_text(p));
            fmu.inst.fail();
            ERROR
        }
    }
}

/// A null pointer for a non-empty array is the importer's mistake, refused.
fn non_null<T>(p: *const T, n: usize) -> Result<(), FmuError> {
    if n > 0 && p.is_null() {
        return Err(FmuError::Length {
            call: "an FMI call",
            what: "a null array",
            given: 0,
            expected: n,
        });
    }
    Ok(())
}

/// A slice from the importer's pointer and length (empty for n = 0 whatever the pointer).
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], FmuError> {
    non_null(p, n)?;
    if n == 0 {
        return Ok(&[]);
    }
    // SAFETY: the importer passes n valid elements
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], FmuError> {
    non_null(p, n)?;
    if n == 0 {
        return Ok(&mut []);
    }
    // SAFETY: the importer passes n writable elements
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

unsafe fn text<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: a C string from the importer
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

// ------------------------------------------------------------------ common functions

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    _fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    _logging_on: c_int,
) -> Component {
    let result = catch_unwind(|| {
        // SAFETY: the importer passes C strings and its callback table (or nulls)
        let name = unsafe { text(instance_name) }
            .unwrap_or("kirchhoff")
            .to_string();
        let (logger, env) = if functions.is_null() {
            (None, std::ptr::null_mut())
        } else {
            let f = unsafe { &*functions };
            (f.logger, f.component_environment)
        };
        let cname = CString::new(name.replace('\0', " ")).unwrap_or_default();
        let guid = unsafe { text(guid) }.unwrap_or("").to_string();
        let location = unsafe { text(resource_location) }.unwrap_or("").to_string();
        let made = bundle::uri_to_path(&location).and_then(|dir| {
            let inst = Instance::from_resources(&dir, Some(&guid))?;
            Ok((dir, inst))
        });
        match made {
            Ok((resources, inst)) => Box::into_raw(Box::new(Fmu {
                inst,
                name: cname,
                logger,
                env,
                resources,
                guid,
            })) as Component,
            Err(e) => {
                log_to(logger, env, &cname, ERROR, "logStatusError", &e.to_string());
                std::ptr::null_mut()
            }
        }
    });
    result.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: from Box::into_raw in fmi2Instantiate, freed once (the importer's contract)
    let _ = catch_unwind(|| drop(unsafe { Box::from_raw(c as *mut Fmu) }));
}

#[no_mangle]
pub extern "C" fn fmi2SetDebugLogging(
    c: Component,
    _on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    guarded(c, false, |_| Ok(OK))
}

#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: Component,
    tolerance_defined: c_int,
    tolerance: f64,
    start: f64,
    stop_defined: c_int,
    stop: f64,
) -> Status {
    guarded(c, false, |f| {
        f.inst.setup_experiment(
            (tolerance_defined != 0).then_some(tolerance),
            start,
            (stop_defined != 0).then_some(stop),
        )?;
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: Component) -> Status {
    guarded(c, false, |f| f.inst.enter_initialization().map(|_| OK))
}

#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: Component) -> Status {
    guarded(c, true, |f| f.inst.exit_initialization().map(|_| OK))
}

#[no_mangle]
pub extern "C" fn fmi2Terminate(c: Component) -> Status {
    guarded(c, false, |f| f.inst.terminate().map(|_| OK))
}

/// Back to the state after fmi2Instantiate: the model read and flattened afresh.
#[no_mangle]
pub extern "C" fn fmi2Reset(c: Component) -> Status {
    guarded(c, false, |f| {
        f.inst = Instance::from_resources(&f.resources, Some(&f.guid))?;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Component,
    vr: *const c_uint,
    n: usize,
    value: *mut f64,
) -> Status {
    guarded(c, false, |f| {
        // SAFETY: n elements each (the importer's contract)
        let (vr, value) = unsafe { (slice(vr, n)?, slice_mut(value, n)?) };
        for (&r, v) in vr.iter().zip(value.iter_mut()) {
            *v = f.inst.get_real(r)?;
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Component,
    vr: *const c_uint,
    n: usize,
    value: *const f64,
) -> Status {
    guarded(c, false, |f| {
        // SAFETY: n elements each (the importer's contract)
        let (vr, value) = unsafe { (slice(vr, n)?, slice(value, n)?) };
        for (&r, &v) in vr.iter().zip(value) {
            f.inst.set_real(r, v)?;
        }
        Ok(OK)
    })
}

/// The FMU has Real variables only: any value reference of another type is unknown.
fn no_such(f: &Fmu, vr: *const c_uint, n: usize) -> Result<Status, FmuError> {
    // SAFETY: n elements (the importer's contract)
    let vr = unsafe { slice(vr, n)? };
    match vr.first() {
        None => Ok(OK),
        Some(&r) => Err(FmuError::UnknownValueReference {
            vr: r,
            end: f.inst.exposed.end_vr(),
        }),
    }
}

macro_rules! no_variables_of_type {
    ($($name:ident: $t:ty),* $(,)?) => {$(
        #[no_mangle]
        pub extern "C" fn $name(c: Component, vr: *const c_uint, n: usize, _value: $t) -> Status {
            guarded(c, false, |f| no_such(f, vr, n))
        }
    )*};
}

no_variables_of_type! {
    fmi2GetInteger: *mut c_int,
    fmi2GetBoolean: *mut c_int,
    fmi2GetString: *mut *const c_char,
    fmi2SetInteger: *const c_int,
    fmi2SetBoolean: *const c_int,
    fmi2SetString: *const *const c_char,
}

macro_rules! unsupported {
    ($($name:ident($($arg:ident: $t:ty),*) => $what:literal;)*) => {$(
        #[no_mangle]
        pub extern "C" fn $name(c: Component, $(_: $t),*) -> Status {
            guarded(c, false, |_| Err(FmuError::Unsupported { call: stringify!($name), what: $what }))
        }
    )*};
}

unsupported! {
    fmi2GetFMUstate(s: *mut *mut c_void) => "saving the FMU state (canGetAndSetFMUstate is false)";
    fmi2SetFMUstate(s: *mut c_void) => "restoring the FMU state (canGetAndSetFMUstate is false)";
    fmi2FreeFMUstate(s: *mut *mut c_void) => "the FMU state (canGetAndSetFMUstate is false)";
    fmi2SerializedFMUstateSize(s: *mut c_void, n: *mut usize) => "serialising the FMU state";
    fmi2SerializeFMUstate(s: *mut c_void, b: *mut c_char, n: usize) => "serialising the FMU state";
    fmi2DeSerializeFMUstate(b: *const c_char, n: usize, s: *mut *mut c_void) => "serialising the FMU state";
    fmi2GetDirectionalDerivative(a: *const c_uint, na: usize, b: *const c_uint, nb: usize, dv: *const f64, df: *mut f64) => "directional derivatives (providesDirectionalDerivative is false)";
    fmi2SetRealInputDerivatives(vr: *const c_uint, n: usize, o: *const c_int, v: *const f64) => "input derivatives (the FMU has no inputs)";
    fmi2GetRealOutputDerivatives(vr: *const c_uint, n: usize, o: *const c_int, v: *mut f64) => "output derivatives (MaxOutputDerivativeOrder is 0)";
    fmi2CancelStep() => "cancelling a step (fmi2DoStep always completes)";
    fmi2GetStatus(k: c_int, v: *mut c_int) => "asynchronous status (fmi2DoStep always completes)";
    fmi2GetRealStatus(k: c_int, v: *mut f64) => "asynchronous status (fmi2DoStep always completes)";
    fmi2GetIntegerStatus(k: c_int, v: *mut c_int) => "asynchronous status (fmi2DoStep always completes)";
    fmi2GetBooleanStatus(k: c_int, v: *mut c_int) => "asynchronous status (fmi2DoStep always completes)";
    fmi2GetStringStatus(k: c_int, v: *mut *const c_char) => "asynchronous status (fmi2DoStep always completes)";
}

// ------------------------------------------------------------------ Co-Simulation

#[no_mangle]
pub extern "C" fn fmi2DoStep(c: Component, t: f64, h: f64, _no_set_prior: c_int) -> Status {
    guarded(c, true, |f| f.inst.do_step(t, h).map(|_| OK))
}

// ------------------------------------------------------------------ Model Exchange

#[no_mangle]
pub extern "C" fn fmi2EnterEventMode(c: Component) -> Status {
    guarded(c, false, |f| f.inst.set_time(f.inst.time()).map(|_| OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: Component, info: *mut EventInfo) -> Status {
    guarded(c, true, |f| {
        let e = f.inst.new_discrete_states()?;
        if info.is_null() {
            return Err(FmuError::Length {
                call: "fmi2NewDiscreteStates",
                what: "the event info",
                given: 0,
                expected: 1,
            });
        }
        // SAFETY: the importer's struct
        let info = unsafe { &mut *info };
        info.new_discrete_states_needed = 0;
        info.terminate_simulation = 0;
        info.nominals_of_continuous_states_changed = 0;
        info.values_of_continuous_states_changed = c_int::from(e.states_changed);
        info.next_event_time_defined = c_int::from(e.next_event_time.is_some());
        info.next_event_time = e.next_event_time.unwrap_or(0.0);
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterContinuousTimeMode(c: Component) -> Status {
    guarded(c, false, |f| f.inst.set_time(f.inst.time()).map(|_| OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: Component,
    _no_set_prior: c_int,
    enter_event_mode: *mut c_int,
    terminate: *mut c_int,
) -> Status {
    guarded(c, false, |_| {
        // SAFETY: the importer's flags (null checked)
        unsafe {
            if !enter_event_mode.is_null() {
                *enter_event_mode = 0;
            }
            if !terminate.is_null() {
                *terminate = 0;
            }
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetTime(c: Component, t: f64) -> Status {
    guarded(c, false, |f| f.inst.set_time(t).map(|_| OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: Component, x: *const f64, n: usize) -> Status {
    guarded(c, false, |f| {
        // SAFETY: n elements
        f.inst.set_states(unsafe { slice(x, n)? }).map(|_| OK)
    })
}

/// Entry points that fill one vector of `n` reals (states, nominals, derivatives, event
/// indicators) from the instance.
macro_rules! vector_out {
    ($($name:ident => $method:ident;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Component, x: *mut f64, n: usize) -> Status {
            guarded(c, false, |f| {
                // SAFETY: n writable elements (the importer's contract)
                let x = unsafe { slice_mut(x, n)? };
                f.inst.$method(x).map(|_| OK)
            })
        }
    )*};
}

vector_out! {
    fmi2GetContinuousStates => get_states;
    fmi2GetNominalsOfContinuousStates => nominals;
    fmi2GetDerivatives => derivatives;
    fmi2GetEventIndicators => event_indicators;
}

#[cfg(test)]
mod tests {
    use super::*;

    const MASS_SPRING: &str = include_str!("../../../models/examples/mass_spring.json");

    /// A resources folder as the exporter writes it, in a fresh temporary folder.
    fn resources(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "kirchhoff-fmu-{tag}-{}/resources",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(bundle::MODEL_FILE), MASS_SPRING).unwrap();
        let guid = bundle::guid(MASS_SPRING, &[]);
        std::fs::write(
            dir.join(bundle::SETTINGS_FILE),
            bundle::settings_json(&guid, &[]),
        )
        .unwrap();
        dir
    }

    /// Through the C entry points alone: instantiate, initialise, ten 1 ms steps, read
    /// x = 5 mm·cos(100·0.01) (the free vibration, rtol 1e-8 of the model), reset, run again
    /// to the same value, free. (Run under valgrind for the leak check in docs/fmi.md.)
    #[test]
    fn issue16_c_api_runs_resets_and_frees() {
        let dir = resources("c-api");
        let uri = CString::new(format!("file://{}", dir.display())).unwrap();
        let guid = CString::new(bundle::guid(MASS_SPRING, &[])).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                c"a".as_ptr(),
                1,
                guid.as_ptr(),
                uri.as_ptr(),
                std::ptr::null(),
                0,
                0,
            )
        };
        assert!(!c.is_null());
        let inst = unsafe { &*(c as *mut Fmu) };
        let np = inst.inst.exposed.n_params();
        let x_vr = (np
            + inst
                .inst
                .exposed
                .vars
                .iter()
                .position(|v| v.name == "mass.x")
                .unwrap()) as c_uint;
        let run = || {
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 0.2), OK);
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
            for k in 0..10 {
                assert_eq!(fmi2DoStep(c, k as f64 * 1e-3, 1e-3, 1), OK);
            }
            let mut x = 0.0;
            assert_eq!(unsafe { fmi2GetReal(c, &x_vr, 1, &mut x) }, OK);
            x
        };
        let first = run();
        assert!(
            (first - 5e-3 * 1f64.cos()).abs() < 5e-9,
            "x(10 ms) = {first} m"
        );
        assert_eq!(fmi2Reset(c), OK);
        assert_eq!(run(), first, "a reset instance runs as a new one");
        assert_eq!(fmi2Terminate(c), OK);
        unsafe { fmi2FreeInstance(c) };
        std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
    }

    /// A wrong GUID or a missing resources folder: no instance (NULL), no panic.
    #[test]
    fn issue16_instantiate_refuses_a_foreign_guid_or_missing_resources() {
        let dir = resources("guid");
        let uri = CString::new(format!("file://{}", dir.display())).unwrap();
        let inst = |guid: &CStr, uri: &CStr| unsafe {
            fmi2Instantiate(
                c"b".as_ptr(),
                1,
                guid.as_ptr(),
                uri.as_ptr(),
                std::ptr::null(),
                0,
                0,
            )
        };
        assert!(inst(c"{00000000-0000-0000-0000-000000000000}", &uri).is_null());
        let guid = CString::new(bundle::guid(MASS_SPRING, &[])).unwrap();
        assert!(inst(&guid, c"file:///nonexistent/resources").is_null());
        // and a null component is an error status, not a crash
        assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 1), ERROR);
        std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
    }
}
