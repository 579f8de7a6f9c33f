//! The fuzzing harness: the bytes are a program of FMI 2.0 calls through the C ABI on one
//! instance of one unit (random value references, NaN/±inf/huge/subnormal values, step sizes,
//! FMU-state bytes, corrupted). A panic that crosses the ABI aborts, which libFuzzer reports;
//! every status must be one of the six FMI statuses.
use std::ffi::{CString, c_void};
use std::ptr;

use flexarm::fmi::abi::*;
use fmi_sys::fmi2 as sys;

unsafe extern "C" fn logger(_env: sys::fmi2ComponentEnvironment, _name: sys::fmi2String, _status: sys::fmi2Status, _category: sys::fmi2String, _message: sys::fmi2String) {}
type PlainLogger = unsafe extern "C" fn(sys::fmi2ComponentEnvironment, sys::fmi2String, sys::fmi2Status, sys::fmi2String, sys::fmi2String);
unsafe extern "C" fn alloc(n: usize, size: usize) -> *mut c_void {
    unsafe { calloc(n, size) }
}
unsafe extern "C" fn release(p: *mut c_void) {
    unsafe { free(p) }
}
unsafe extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// Reads the program's bytes; past the end every read is 0.
struct Bytes<'a>(&'a [u8]);
impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        let (&b, rest) = self.0.split_first().unwrap_or((&0, &[]));
        self.0 = rest;
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.byte(), self.byte(), self.byte(), self.byte()])
    }
    fn real(&mut self) -> f64 {
        const SPECIAL: [f64; 12] = [0.0, -0.0, 1.0, -1.0, 1e-3, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300, f64::MIN_POSITIVE / 4.0, 5e-324];
        match self.byte() % 4 {
            0 => SPECIAL[self.byte() as usize % SPECIAL.len()],
            1 => f64::from_bits(u64::from(self.u32()) << 32 | u64::from(self.u32())),
            _ => (self.byte() as f64 - 128.0) / 16.0,
        }
    }
}

/// Mostly valid value references, sometimes any u32.
fn vr(b: &mut Bytes, count: u32) -> u32 {
    if b.byte() < 230 { b.byte() as u32 % count.max(1) } else { b.u32() }
}

fn valid(status: sys::fmi2Status) {
    assert!(status <= sys::fmi2Status_fmi2Pending, "invalid status {status}");
}

pub fn run(unit: usize, data: &[u8]) {
    let specs = flexarm::units::catalog(flexarm::JOINTS);
    let spec = &specs[unit];
    let guid = CString::new(flexarm::fmi::guid(spec)).unwrap();
    let name = CString::new(spec.model_identifier.clone()).unwrap();
    let functions = sys::fmi2CallbackFunctions {
        // SAFETY: the layer calls the logger with the format string and no variadic argument.
        logger: Some(unsafe { std::mem::transmute::<PlainLogger, unsafe extern "C" fn(sys::fmi2ComponentEnvironment, sys::fmi2String, sys::fmi2Status, sys::fmi2String, sys::fmi2String, ...)>(logger) }),
        allocateMemory: Some(alloc),
        freeMemory: Some(release),
        stepFinished: None,
        componentEnvironment: ptr::null_mut(),
    };
    let mut b = Bytes(data);
    let logging = b.byte() & 1;
    let c = unsafe { fmi2Instantiate(name.as_ptr(), sys::fmi2Type_fmi2CoSimulation, guid.as_ptr(), c"file:///tmp".as_ptr(), &functions, 0, logging as i32) };
    assert!(!c.is_null());
    let vr_count = spec.variables.len() as u32;
    let mut states: Vec<sys::fmi2FMUstate> = Vec::new();
    let mut time = 0.0;
    for _ in 0..256 {
        if b.0.is_empty() {
            break;
        }
        let status = match b.byte() % 16 {
            0 => unsafe { fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) },
            1 => unsafe { fmi2EnterInitializationMode(c) },
            2 => unsafe { fmi2ExitInitializationMode(c) },
            3 | 4 | 5 => {
                let r = [vr(&mut b, vr_count)];
                let v = [b.real()];
                unsafe { fmi2SetReal(c, r.as_ptr(), 1, v.as_ptr()) }
            }
            6 => {
                let r = [vr(&mut b, vr_count)];
                let v = [b.u32() as i32];
                unsafe { fmi2SetInteger(c, r.as_ptr(), 1, v.as_ptr()) }
            }
            7 => {
                let r = [vr(&mut b, vr_count)];
                let v = [b.byte() as i32 - 1];
                unsafe { fmi2SetBoolean(c, r.as_ptr(), 1, v.as_ptr()) }
            }
            8 | 9 => {
                let r = [vr(&mut b, vr_count), vr(&mut b, vr_count)];
                let mut v = [0.0; 2];
                unsafe { fmi2GetReal(c, r.as_ptr(), 2, v.as_mut_ptr()) }
            }
            10 | 11 => {
                let h = if b.byte() < 200 { 1e-3 } else { b.real() };
                let s = unsafe { fmi2DoStep(c, time, h, 1) };
                if s == sys::fmi2Status_fmi2OK || s == sys::fmi2Status_fmi2Warning {
                    time += h;
                }
                s
            }
            12 => {
                let mut s: sys::fmi2FMUstate = ptr::null_mut();
                let status = unsafe { fmi2GetFMUstate(c, &mut s) };
                if !s.is_null() {
                    states.push(s);
                }
                status
            }
            13 => match states.last() {
                Some(&s) => unsafe { fmi2SetFMUstate(c, s) },
                None => sys::fmi2Status_fmi2OK,
            },
            14 => {
                // Serialize the last state, damage it, deserialize.
                let Some(&s) = states.last() else { continue };
                let mut size = 0usize;
                if unsafe { fmi2SerializedFMUstateSize(c, s, &mut size) } != sys::fmi2Status_fmi2OK {
                    continue;
                }
                let mut bytes = vec![0u8; size];
                valid(unsafe { fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr() as *mut sys::fmi2Byte, size) });
                match b.byte() % 3 {
                    0 => bytes.truncate(b.byte() as usize % (size + 1)),
                    1 if size > 0 => {
                        let i = b.u32() as usize % size;
                        bytes[i] ^= b.byte();
                    }
                    _ => {}
                }
                let mut back: sys::fmi2FMUstate = ptr::null_mut();
                let status = unsafe { fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const sys::fmi2Byte, bytes.len(), &mut back) };
                if !back.is_null() {
                    states.push(back);
                }
                status
            }
            _ => match b.byte() % 3 {
                0 => unsafe { fmi2Terminate(c) },
                1 => {
                    time = 0.0;
                    unsafe { fmi2Reset(c) }
                }
                _ => {
                    let mut t = 0.0;
                    unsafe { fmi2GetRealStatus(c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut t) }
                }
            },
        };
        valid(status);
    }
    for mut s in states {
        valid(unsafe { fmi2FreeFMUstate(c, &mut s) });
    }
    unsafe { fmi2FreeInstance(c) };
}
