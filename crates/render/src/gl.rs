//! A headless OpenGL context: EGL on Mesa's surfaceless platform (software rendering through
//! llvmpipe when there is no GPU), current on the thread that made it.
//!
//! The EGL calls go through the `khronos-egl` crate's dynamic API: the system's `libEGL.so.1`
//! (libglvnd's dispatcher, Debian `libegl1`) is loaded on the first render ([`api`]), with an
//! install hint when it is missing, so nothing that links this crate needs libEGL to start,
//! build or import: the Python wheel carries MuJoCo and Box2D but not the GL stack, which is
//! the machine's (its driver could not be carried anyway). The display comes from EGL 1.5's
//! `eglGetPlatformDisplay` on the `EGL_MESA_platform_surfaceless` platform.
//!
//! `libmujoco` links no OpenGL: its `mjr_*` functions look through the process's loaded objects
//! (`dl_iterate_phdr`) for one named `libEGL.so*` and take `eglGetProcAddress` from it, which
//! finds the library loaded here (a local handle is enough, as it is for a library a Python
//! extension module links); and a [`GlContext`] is current before any MuJoCo GL call
//! ([`mujoco::visual::CurrentGl`]).

use std::cell::RefCell;
use std::marker::PhantomData;
use std::rc::{Rc, Weak};
use std::sync::OnceLock;

use khronos_egl as egl;

use crate::Error;

/// The EGL 1.5 API of the library loaded at run time.
type Egl = egl::DynamicInstance<egl::EGL1_5>;

/// The file [`api`] loads: libglvnd's EGL, whatever the vendor behind it. Its name must start
/// with `libEGL.so`: that is how libmujoco recognises it among the loaded objects.
const LIBEGL: &str = "libEGL.so.1";

/// The process's EGL, loaded once on first use.
///
/// # Errors
/// [`Error::Gl`] when `libEGL.so.1` cannot be loaded or lacks an EGL 1.5 entry point, saying
/// what to install.
pub fn api() -> Result<&'static Egl, Error> {
    static API: OnceLock<Result<Egl, String>> = OnceLock::new();
    API.get_or_init(|| {
        // SAFETY: LIBEGL is the system's EGL library; loading it runs only its own
        // initialisers, and `load_required_from_filename` resolves every EGL 1.5 entry point
        // (failing if one is missing) before any is called through the returned instance.
        unsafe { Egl::load_required_from_filename(LIBEGL) }.map_err(|e| {
            format!(
                "cannot load {LIBEGL} ({e}): rendering needs the system's EGL with Mesa's \
                 driver and software renderer (Debian: apt-get install libegl1 libegl-mesa0 \
                 libgl1-mesa-dri)"
            )
        })
    })
    .as_ref()
    .map_err(|e| Error::Gl(e.clone()))
}

/// `EGL_PLATFORM_SURFACELESS_MESA`, from the `EGL_MESA_platform_surfaceless` extension (not in
/// the core API, so not among the crate's constants).
const PLATFORM_SURFACELESS_MESA: egl::Enum = 0x31DD;

/// An EGL error as the specification names it, with its code: `EGL_BAD_DISPLAY (0x3008)`.
fn describe(e: egl::Error) -> String {
    // The crate's variants are the specification's names in CamelCase: `BadDisplay`.
    let mut name = String::from("EGL");
    for c in format!("{e:?}").chars() {
        if c.is_ascii_uppercase() {
            name.push('_');
        }
        name.push(c.to_ascii_uppercase());
    }
    format!("{name} (0x{:04x})", e.native())
}

/// `what` failed with EGL's error `e`, as text for [`Error::Gl`].
fn failed(what: &str, e: egl::Error) -> String {
    format!("{what}: {}", describe(e))
}

/// The process's surfaceless EGL display, initialised once and never terminated: terminating a
/// display that other threads' contexts still use would pull the rug from under them.
#[derive(Clone, Copy)]
struct Display(egl::Display);

// SAFETY: an EGLDisplay is a process-wide handle that EGL allows any thread to use; the
// pointer is only passed back to EGL.
unsafe impl Send for Display {}
// SAFETY: as above; EGL serialises access to a display internally.
unsafe impl Sync for Display {}

fn display() -> Result<Display, Error> {
    static DISPLAY: OnceLock<Result<Display, String>> = OnceLock::new();
    DISPLAY
        .get_or_init(|| {
            let api = api().map_err(|e| e.to_string())?;
            // The client extensions (EGL_NO_DISPLAY); none at all when EGL cannot list them.
            let ext = api
                .query_string(None, egl::EXTENSIONS)
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if !ext.contains("EGL_MESA_platform_surfaceless") {
                return Err(format!(
                    "EGL has no surfaceless platform (client extensions: `{ext}`): install \
                     Mesa's EGL driver and software renderer (Debian: libegl-mesa0 \
                     libgl1-mesa-dri)"
                ));
            }
            // SAFETY: the surfaceless platform takes EGL_DEFAULT_DISPLAY (null) as its native
            // display, and the attribute list is empty (ATTRIB_NONE alone).
            let dpy = unsafe {
                api.get_platform_display(
                    PLATFORM_SURFACELESS_MESA,
                    egl::DEFAULT_DISPLAY,
                    &[egl::ATTRIB_NONE],
                )
            }
            .map_err(|e| failed("eglGetPlatformDisplay(SURFACELESS_MESA) failed", e))?;
            api.initialize(dpy)
                .map_err(|e| failed("eglInitialize failed", e))?;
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
    display: egl::Display,
    context: egl::Context,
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
        let api = api()?;
        let attribs = [
            egl::SURFACE_TYPE,
            egl::PBUFFER_BIT,
            egl::RENDERABLE_TYPE,
            egl::OPENGL_BIT,
            egl::RED_SIZE,
            8,
            egl::GREEN_SIZE,
            8,
            egl::BLUE_SIZE,
            8,
            egl::DEPTH_SIZE,
            24,
            egl::NONE,
        ];
        let no_config = |why: String| {
            Error::Gl(format!(
                "no EGL config renders desktop OpenGL ({why}); is Mesa's software renderer \
                 installed (Debian: libgl1-mesa-dri)?"
            ))
        };
        let config = api
            .choose_first_config(dpy, &attribs)
            .map_err(|e| no_config(describe(e)))?
            .ok_or_else(|| no_config("none matches".into()))?;
        api.bind_api(egl::OPENGL_API)
            .map_err(|e| Error::Gl(failed("eglBindAPI(EGL_OPENGL_API) failed", e)))?;
        // No share context; empty attribute list.
        let context = api
            .create_context(dpy, config, None, &[egl::NONE])
            .map_err(|e| Error::Gl(failed("eglCreateContext failed", e)))?;
        // Surfaceless contexts take EGL_NO_SURFACE for both draw and read.
        if let Err(e) = api.make_current(dpy, None, None, Some(context)) {
            let e = failed("eglMakeCurrent(EGL_NO_SURFACE) failed", e);
            // The context was created above and is not current anywhere; the error to report is
            // eglMakeCurrent's.
            let _ = api.destroy_context(dpy, context);
            return Err(Error::Gl(e));
        }
        Ok(GlContext {
            display: dpy,
            context,
            _thread: PhantomData,
        })
    }

    /// The EGL vendor string (e.g. "Mesa Project"), for diagnostics.
    pub fn vendor(&self) -> String {
        api()
            .ok()
            .and_then(|api| api.query_string(Some(self.display), egl::VENDOR).ok())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    }
}

impl Drop for GlContext {
    fn drop(&mut self) {
        // This thread made the context current (the type is !Send): release it, then destroy
        // it, then EGL's state for this thread. The display stays initialised for other
        // contexts. A failure here has no one to report to (as before: the results are
        // dropped).
        // A context exists, so EGL was loaded.
        if let Ok(api) = api() {
            let _ = api.make_current(self.display, None, None, None);
            let _ = api.destroy_context(self.display, self.context);
            let _ = api.release_thread();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn egl_errors_are_named_as_the_specification_names_them() {
        assert_eq!(describe(egl::Error::BadDisplay), "EGL_BAD_DISPLAY (0x3008)");
        assert_eq!(
            describe(egl::Error::NotInitialized),
            "EGL_NOT_INITIALIZED (0x3001)"
        );
        assert_eq!(
            describe(egl::Error::BadCurrentSurface),
            "EGL_BAD_CURRENT_SURFACE (0x3007)"
        );
        assert_eq!(
            failed("eglInitialize failed", egl::Error::BadAlloc),
            "eglInitialize failed: EGL_BAD_ALLOC (0x3003)"
        );
    }

    /// One context per thread, current there while a handle lives, released when the last one
    /// drops, and made again on the next use; another thread gets its own.
    #[test]
    fn each_thread_has_its_own_current_context() {
        let a = GlContext::current().unwrap();
        let b = GlContext::current().unwrap();
        assert!(Rc::ptr_eq(&a, &b));
        assert_eq!(api().unwrap().get_current_context(), Some(a.context));
        assert!(!a.vendor().is_empty());
        drop((a, b));
        assert_eq!(api().unwrap().get_current_context(), None);
        let c = GlContext::current().unwrap();
        assert_eq!(api().unwrap().get_current_context(), Some(c.context));
        let other = std::thread::spawn(|| {
            let d = GlContext::current().unwrap();
            api().unwrap().get_current_context() == Some(d.context)
        });
        assert!(other.join().unwrap());
        assert_eq!(api().unwrap().get_current_context(), Some(c.context));
    }
}
