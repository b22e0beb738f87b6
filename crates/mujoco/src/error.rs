//! What can go wrong, and the process-global hooks through which MuJoCo reports errors and
//! warnings (installed once, together with the library version check).

use std::ffi::{c_char, CStr};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use crate::{sys, VERSION};

/// How many MuJoCo warnings the hook prints before it only counts.
const WARNINGS_PRINTED: u64 = 20;

/// What can go wrong in this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MjError {
    /// The linked library is not the version of the header the bindings came from.
    #[error(
        "the MuJoCo library reports version {library} but the bindings were generated for {header}: \
         the header and the shared library come from different installs (reinstall \
         libmujoco-dev 2.2.2 or fix MUJOCO_DIR / LD_LIBRARY_PATH)"
    )]
    Version {
        /// `mj_version()` of the loaded library.
        library: i32,
        /// `mjVERSION_HEADER` of the header.
        header: i32,
    },
    /// The XML text is empty.
    #[error("the MJCF text is empty")]
    EmptyXml,
    /// The XML text cannot be handed to MuJoCo.
    #[error("the MJCF text cannot be loaded: {0}")]
    BadXml(String),
    /// MuJoCo's parser or compiler rejected the model; the text is MuJoCo's own message.
    #[error("MuJoCo rejected the model: {0}")]
    Compile(String),
    /// MuJoCo could not allocate something.
    #[error("MuJoCo could not allocate {0}")]
    Alloc(&'static str),
    /// A buffer has the wrong length for this model.
    #[error("{what} has {got} values but the model has {expected}")]
    Length {
        /// Which buffer.
        what: &'static str,
        /// Length the model needs.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A body id the model does not have (e.g. the body a camera tracks).
    #[error("body {body} is not in the model: it has {nbody} bodies, the world body 0 included")]
    NoBody {
        /// The id asked for.
        body: usize,
        /// The model's body count.
        nbody: usize,
    },
    /// An argument out of its range; the text says which and what it takes.
    #[error("{0}")]
    Argument(String),
    /// Rendering pieces (scene, GPU context, state) of different models were mixed.
    #[error(
        "{0} belongs to another model: make the scene, the render context and the state from \
         the same Arc<Model>"
    )]
    OtherModel(&'static str),
    /// MuJoCo made no offscreen framebuffer for the model.
    #[error(
        "MuJoCo made no offscreen framebuffer: give the model a positive \
         <visual><global offwidth=\"..\" offheight=\"..\"/>"
    )]
    NoOffscreen,
    /// A viewport that does not lie in the offscreen buffer.
    #[error(
        "the viewport (left {}, bottom {}, {}×{}) does not lie in the {}×{} offscreen buffer: \
         draw a smaller picture or raise the model's <visual><global offwidth offheight>",
        viewport.0, viewport.1, viewport.2, viewport.3, offscreen.0, offscreen.1
    )]
    Viewport {
        /// `(left, bottom, width, height)` asked for.
        viewport: (u32, u32, u32, u32),
        /// Width and height of the offscreen buffer.
        offscreen: (u32, u32),
    },
    /// A control value is NaN or infinite.
    #[error("control {index} is {value}: controls must be finite")]
    NonFiniteControl {
        /// Actuator index.
        index: usize,
        /// The offending value.
        value: f64,
    },
}

static WARNINGS_SEEN: AtomicU64 = AtomicU64::new(0);

/// Total MuJoCo warnings reported through the global hook by this process so far.
pub fn warnings_reported() -> u64 {
    WARNINGS_SEEN.load(Ordering::Relaxed)
}

/// Turn a C message into text (lossy), for the hooks.
///
/// # Safety
/// `msg` is null or a NUL-terminated string.
unsafe fn message(msg: *const c_char) -> String {
    if msg.is_null() {
        String::from("(no message)")
    } else {
        // SAFETY: the caller guarantees a NUL-terminated string.
        unsafe { CStr::from_ptr(msg) }
            .to_string_lossy()
            .into_owned()
    }
}

/// MuJoCo's fatal-error hook: MuJoCo cannot continue after it, so print and abort.
unsafe extern "C" fn on_error(msg: *const c_char) {
    // SAFETY: MuJoCo passes a NUL-terminated message.
    let text = unsafe { message(msg) };
    eprintln!("MuJoCo fatal error: {text}\n(aborting: MuJoCo cannot continue after an error)");
    std::process::abort();
}

/// MuJoCo's warning hook: count, print the first few to stderr.
unsafe extern "C" fn on_warning(msg: *const c_char) {
    let n = WARNINGS_SEEN.fetch_add(1, Ordering::Relaxed) + 1;
    if n <= WARNINGS_PRINTED {
        // SAFETY: MuJoCo passes a NUL-terminated message.
        let text = unsafe { message(msg) };
        let tail = if n == WARNINGS_PRINTED {
            " (further MuJoCo warnings are counted, not printed)"
        } else {
            ""
        };
        eprintln!("MuJoCo warning: {text}{tail}");
    }
}

/// Install the hooks and check the library version, once per process.
pub(crate) fn init() -> Result<(), MjError> {
    static INIT: OnceLock<Result<(), MjError>> = OnceLock::new();
    INIT.get_or_init(|| {
        // SAFETY: the hooks are process-global function pointers that MuJoCo reads when it
        // reports; this runs once (OnceLock) before any model is compiled by this crate, and
        // both handlers are thread-safe (stderr + an atomic). `addr_of_mut!` avoids making a
        // reference to the `static mut`.
        unsafe {
            *std::ptr::addr_of_mut!(sys::mju_user_error) = Some(on_error);
            *std::ptr::addr_of_mut!(sys::mju_user_warning) = Some(on_warning);
        }
        // SAFETY: mj_version has no arguments and returns a constant.
        let library = unsafe { sys::mj_version() };
        let header = sys::mjVERSION_HEADER as i32;
        if library != header || header != VERSION {
            return Err(MjError::Version { library, header });
        }
        Ok(())
    })
    .clone()
}

/// The linked library's version string, e.g. `"2.2.2"`.
pub fn version_string() -> String {
    // SAFETY: mj_versionString returns a pointer to a static NUL-terminated string.
    unsafe { CStr::from_ptr(sys::mj_versionString()) }
        .to_string_lossy()
        .into_owned()
}
