//! A headless OpenGL context: EGL on Mesa's surfaceless platform (software rendering through
//! llvmpipe when there is no GPU), current on the thread that made it.
//!
//! The EGL entry points are declared by hand (EGL 1.4's stable C ABI, a dozen functions);
//! `build.rs` links `libEGL`. `eglGetPlatformDisplayEXT` is an extension and is looked up with
//! `eglGetProcAddress`.

use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr};
use std::marker::PhantomData;
use std::rc::{Rc, Weak};
use std::sync::OnceLock;

use crate::Error;

type EglDisplay = *mut c_void;
type EglConfig = *mut c_void;
type EglContext = *mut c_void;
type EglSurface = *mut c_void;
type EglInt = i32;
type EglBoolean = u32;
type EglEnum = u32;

const EGL_FALSE: EglBoolean = 0;
const EGL_SUCCESS: EglInt = 0x3000;
const EGL_NONE: EglInt = 0x3038;
const EGL_EXTENSIONS: EglInt = 0x3055;
const EGL_VENDOR: EglInt = 0x3053;
const EGL_SURFACE_TYPE: EglInt = 0x3033;
const EGL_PBUFFER_BIT: EglInt = 0x0001;
const EGL_RENDERABLE_TYPE: EglInt = 0x3040;
const EGL_OPENGL_BIT: EglInt = 0x0008;
const EGL_RED_SIZE: EglInt = 0x3024;
const EGL_GREEN_SIZE: EglInt = 0x3023;
const EGL_BLUE_SIZE: EglInt = 0x3022;
const EGL_DEPTH_SIZE: EglInt = 0x3025;
const EGL_OPENGL_API: EglEnum = 0x30A2;
const EGL_PLATFORM_SURFACELESS_MESA: EglEnum = 0x31DD;

type GetPlatformDisplayExt = unsafe extern "C" fn(
    platform: EglEnum,
    native: *mut c_void,
    attribs: *const EglInt,
) -> EglDisplay;

extern "C" {
    fn eglGetProcAddress(name: *const c_char) -> *mut c_void;
    fn eglGetError() -> EglInt;
    fn eglQueryString(display: EglDisplay, name: EglInt) -> *const c_char;
    fn eglInitialize(display: EglDisplay, major: *mut EglInt, minor: *mut EglInt) -> EglBoolean;
    fn eglChooseConfig(
        display: EglDisplay,
        attribs: *const EglInt,
        configs: *mut EglConfig,
        size: EglInt,
        count: *mut EglInt,
    ) -> EglBoolean;
    fn eglBindAPI(api: EglEnum) -> EglBoolean;
    fn eglCreateContext(
        display: EglDisplay,
        config: EglConfig,
        share: EglContext,
        attribs: *const EglInt,
    ) -> EglContext;
    fn eglMakeCurrent(
        display: EglDisplay,
        draw: EglSurface,
        read: EglSurface,
        context: EglContext,
    ) -> EglBoolean;
    fn eglDestroyContext(display: EglDisplay, context: EglContext) -> EglBoolean;
    fn eglReleaseThread() -> EglBoolean;
}

/// What EGL reported last on this thread, as text for error messages.
fn last_error() -> String {
    // SAFETY: eglGetError takes no arguments and only reads thread-local state.
    let code = unsafe { eglGetError() };
    let name = match code {
        EGL_SUCCESS => "EGL_SUCCESS",
        0x3001 => "EGL_NOT_INITIALIZED",
        0x3002 => "EGL_BAD_ACCESS",
        0x3003 => "EGL_BAD_ALLOC",
        0x3004 => "EGL_BAD_ATTRIBUTE",
        0x3005 => "EGL_BAD_CONFIG",
        0x3006 => "EGL_BAD_CONTEXT",
        0x3008 => "EGL_BAD_DISPLAY",
        0x3009 => "EGL_BAD_MATCH",
        0x300C => "EGL_BAD_PARAMETER",
        _ => "unknown EGL error",
    };
    format!("{name} (0x{code:04x})")
}

/// The process's surfaceless EGL display, initialised once and never terminated: terminating a
/// display that other threads' contexts still use would pull the rug from under them.
#[derive(Clone, Copy)]
struct Display(EglDisplay);

// SAFETY: an EGLDisplay is a process-wide handle that EGL allows any thread to use; the
// pointer is only passed back to EGL.
unsafe impl Send for Display {}
// SAFETY: as above; EGL serialises access to a display internally.
unsafe impl Sync for Display {}

fn display() -> Result<Display, Error> {
    static DISPLAY: OnceLock<Result<Display, String>> = OnceLock::new();
    DISPLAY
        .get_or_init(|| {
            let fail = |what: &str| format!("{what}: {}", last_error());
            // SAFETY: EGL_NO_DISPLAY query of client extensions: a static NUL-terminated string
            // or null.
            let ext = unsafe { eglQueryString(std::ptr::null_mut(), EGL_EXTENSIONS) };
            let ext = if ext.is_null() {
                String::new()
            } else {
                // SAFETY: non-null, NUL-terminated and static (owned by EGL).
                unsafe { CStr::from_ptr(ext) }
                    .to_string_lossy()
                    .into_owned()
            };
            if !ext.contains("EGL_MESA_platform_surfaceless") {
                return Err(format!(
                    "EGL has no surfaceless platform (client extensions: `{ext}`): install \
                     Mesa's EGL driver and software renderer (Debian: libegl-mesa0 \
                     libgl1-mesa-dri)"
                ));
            }
            // SAFETY: the name is NUL-terminated; the result is null or the extension's entry
            // point, whose signature is the one EGL_EXT_platform_base specifies.
            let get = unsafe { eglGetProcAddress(c"eglGetPlatformDisplayEXT".as_ptr()) };
            if get.is_null() {
                return Err(fail("eglGetPlatformDisplayEXT is missing"));
            }
            // SAFETY: see above: a non-null pointer to a function of this type.
            let get: GetPlatformDisplayExt = unsafe { std::mem::transmute(get) };
            // SAFETY: surfaceless takes EGL_DEFAULT_DISPLAY (null) and no attributes.
            let dpy = unsafe {
                get(
                    EGL_PLATFORM_SURFACELESS_MESA,
                    std::ptr::null_mut(),
                    std::ptr::null(),
                )
            };
            if dpy.is_null() {
                return Err(fail("eglGetPlatformDisplayEXT(SURFACELESS_MESA) failed"));
            }
            let (mut major, mut minor) = (0, 0);
            // SAFETY: a display from EGL and two valid out pointers.
            if unsafe { eglInitialize(dpy, &mut major, &mut minor) } == EGL_FALSE {
                return Err(fail("eglInitialize failed"));
            }
            Ok(Display(dpy))
        })
        .clone()
        .map_err(Error::Gl)
}

/// An OpenGL (compatibility profile) context with no surface, current on the thread that
/// created it until dropped. Not `Send`: EGL binds a context to one thread.
///
/// There is at most one per thread: [`GlContext::current`] hands out the thread's context,
/// making it on first use; it is destroyed when the last handle is dropped.
pub struct GlContext {
    display: EglDisplay,
    context: EglContext,
    /// `*const ()` keeps the type `!Send + !Sync`.
    _thread: PhantomData<*const ()>,
}

// SAFETY: a GlContext is made current on the thread that creates it (`create`) and released
// only in its Drop; it is `!Send` (`_thread`), so it is reachable only on that thread; it is
// the thread's only context (`current` hands out the one per thread), so no other context is
// made current in between; and nothing in this crate changes its pixel-store state.
unsafe impl mujoco::visual::CurrentGl for GlContext {}

impl std::fmt::Debug for GlContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GlContext").finish_non_exhaustive()
    }
}

thread_local! {
    static CURRENT: RefCell<Weak<GlContext>> = const { RefCell::new(Weak::new()) };
}

impl GlContext {
    /// This thread's context, created and made current on first use.
    ///
    /// # Errors
    /// [`Error::Gl`] naming the EGL call that failed and what to install.
    pub fn current() -> Result<Rc<GlContext>, Error> {
        CURRENT.with(|cell| {
            if let Some(ctx) = cell.borrow().upgrade() {
                return Ok(ctx);
            }
            let ctx = Rc::new(GlContext::create()?);
            *cell.borrow_mut() = Rc::downgrade(&ctx);
            Ok(ctx)
        })
    }

    /// Create a context on the surfaceless display and make it current on this thread.
    fn create() -> Result<GlContext, Error> {
        let Display(dpy) = display()?;
        let fail = |what: &str| Error::Gl(format!("{what}: {}", last_error()));
        let attribs = [
            EGL_SURFACE_TYPE,
            EGL_PBUFFER_BIT,
            EGL_RENDERABLE_TYPE,
            EGL_OPENGL_BIT,
            EGL_RED_SIZE,
            8,
            EGL_GREEN_SIZE,
            8,
            EGL_BLUE_SIZE,
            8,
            EGL_DEPTH_SIZE,
            24,
            EGL_NONE,
        ];
        let mut config: EglConfig = std::ptr::null_mut();
        let mut n = 0;
        // SAFETY: the attribute list ends with EGL_NONE; one config slot and a count pointer.
        let ok = unsafe { eglChooseConfig(dpy, attribs.as_ptr(), &mut config, 1, &mut n) };
        if ok == EGL_FALSE || n < 1 {
            return Err(Error::Gl(format!(
                "no EGL config renders desktop OpenGL ({}); is Mesa's software renderer \
                 installed (Debian: libgl1-mesa-dri)?",
                last_error()
            )));
        }
        // SAFETY: a plain enum argument.
        if unsafe { eglBindAPI(EGL_OPENGL_API) } == EGL_FALSE {
            return Err(fail("eglBindAPI(EGL_OPENGL_API) failed"));
        }
        let none = [EGL_NONE];
        // SAFETY: display and config come from EGL; no share context; empty attribute list.
        let context = unsafe { eglCreateContext(dpy, config, std::ptr::null_mut(), none.as_ptr()) };
        if context.is_null() {
            return Err(fail("eglCreateContext failed"));
        }
        // SAFETY: a context of this display; surfaceless contexts take EGL_NO_SURFACE for both.
        let ok =
            unsafe { eglMakeCurrent(dpy, std::ptr::null_mut(), std::ptr::null_mut(), context) };
        if ok == EGL_FALSE {
            let e = fail("eglMakeCurrent(EGL_NO_SURFACE) failed");
            // SAFETY: the context was created above and is not current anywhere.
            unsafe { eglDestroyContext(dpy, context) };
            return Err(e);
        }
        Ok(GlContext {
            display: dpy,
            context,
            _thread: PhantomData,
        })
    }

    /// The EGL vendor string (e.g. "Mesa Project"), for diagnostics.
    pub fn vendor(&self) -> String {
        // SAFETY: an initialised display; the result is null or a static string.
        let p = unsafe { eglQueryString(self.display, EGL_VENDOR) };
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: non-null, NUL-terminated, owned by EGL.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    }
}

impl Drop for GlContext {
    fn drop(&mut self) {
        // SAFETY: this thread made the context current (the type is !Send); release it, then
        // destroy it. The display stays initialised for other contexts.
        unsafe {
            eglMakeCurrent(
                self.display,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
            );
            eglDestroyContext(self.display, self.context);
            eglReleaseThread();
        }
    }
}
