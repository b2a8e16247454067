//! `render()` for worlds and environments: the simulator's picture (teachbots_sim::render,
//! the same as the figures of a run) as an RGB array.

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use teachbots_sim::World;

use crate::arrays;
use crate::errors;

/// The arena with every trail, `(H, W, 3)` uint8, the longer side `max_px` (16..=4096).
pub fn rgb<'py>(py: Python<'py>, w: &World, max_px: u32) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
    if !(16..=4096).contains(&max_px) {
        return Err(errors::value(format!(
            "max_px {max_px} is outside 16..=4096"
        )));
    }
    let png = teachbots_sim::render::png(w, max_px).map_err(|e| errors::value(e.to_string()))?;
    // The simulator draws on an opaque background, so the decoded (premultiplied) RGBA is
    // the plain colour; the alpha channel is dropped.
    let pm = tiny_skia::Pixmap::decode_png(&png)
        .map_err(|e| errors::InternalError::new_err(format!("render: {e}")))?;
    let (wd, ht) = (pm.width() as usize, pm.height() as usize);
    let mut v = Vec::with_capacity(wd * ht * 3);
    for px in pm.data().chunks_exact(4) {
        v.extend_from_slice(&px[..3]);
    }
    arrays::array(py, &[ht, wd, 3], v)
}
