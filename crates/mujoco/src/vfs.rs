//! The in-memory virtual file system MJCF text is loaded through.

use std::ffi::{c_int, CStr};
use std::ptr::NonNull;

use crate::{sys, MjError};

/// A heap-allocated, initialised `mjVFS` (2 MB: never on the stack), freed on drop.
pub(crate) struct Vfs(NonNull<sys::mjVFS>);

impl Vfs {
    fn new() -> Result<Self, MjError> {
        let layout = std::alloc::Layout::new::<sys::mjVFS>();
        // SAFETY: the layout has a non-zero size; all-zero bytes are a valid mjVFS (plain ints,
        // chars and null pointers).
        let raw = unsafe { std::alloc::alloc_zeroed(layout) }.cast::<sys::mjVFS>();
        let ptr = NonNull::new(raw).ok_or(MjError::Alloc("a virtual file system"))?;
        // SAFETY: ptr points to a zeroed, properly aligned mjVFS that we own.
        unsafe { sys::mj_defaultVFS(ptr.as_ptr()) };
        Ok(Vfs(ptr))
    }

    /// A VFS holding one file `name` with the bytes `text` (`size` is `text.len()`, already
    /// checked to fit a `c_int` and to be positive by the caller).
    pub(crate) fn holding(name: &CStr, text: &[u8], size: c_int) -> Result<Self, MjError> {
        debug_assert_eq!(usize::try_from(size).ok(), Some(text.len()));
        let vfs = Vfs::new()?;
        // SAFETY: the VFS is initialised and empty; the name is NUL-terminated; size > 0 (checked
        // by the caller, so mj_makeEmptyFileVFS cannot mju_error).
        let rc = unsafe { sys::mj_makeEmptyFileVFS(vfs.0.as_ptr(), name.as_ptr(), size) };
        if rc != 0 {
            return Err(MjError::Alloc("a virtual file"));
        }
        // SAFETY: the VFS is initialised and the name is NUL-terminated.
        let index = unsafe { sys::mj_findFileVFS(vfs.0.as_ptr(), name.as_ptr()) };
        let index = usize::try_from(index).map_err(|_| MjError::Alloc("a virtual file"))?;
        // SAFETY: index < nfile, so filedata[index] is a MuJoCo-allocated buffer of `size` bytes
        // (or null if that allocation failed, checked); the source has exactly `size` bytes and
        // the regions cannot overlap.
        unsafe {
            let dst = (*vfs.0.as_ptr()).filedata[index].cast::<u8>();
            if dst.is_null() {
                return Err(MjError::Alloc("a virtual file"));
            }
            std::ptr::copy_nonoverlapping(text.as_ptr(), dst, text.len());
        }
        Ok(vfs)
    }

    /// The raw pointer, for `mj_loadXML`.
    pub(crate) fn as_ptr(&self) -> *const sys::mjVFS {
        self.0.as_ptr()
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: the VFS was initialised by mj_defaultVFS; mj_deleteVFS frees the file buffers
        // MuJoCo allocated, then we free the struct with the layout it was allocated with.
        unsafe {
            sys::mj_deleteVFS(self.0.as_ptr());
            std::alloc::dealloc(
                self.0.as_ptr().cast(),
                std::alloc::Layout::new::<sys::mjVFS>(),
            );
        }
    }
}
