//! Array arguments from Python, checked once where they come in.
//!
//! * An integer argument (advice, wheel commands, Q-tables) may be a numpy array of any integer
//!   dtype, or anything `numpy.asarray` makes one of (a list). It is converted to the type the
//!   simulator takes when every value fits, and refused otherwise with a `ValueError` that
//!   names the argument, the value, its index and the dtype. numpy's own casts would not do:
//!   `astype` wraps 300 to 44 in uint8 without a word.
//! * An `out=` array must be a writeable, C-contiguous float64 array; anything else is a
//!   `ValueError` naming it. (numpy's borrow of a read-only array panics, and a panic reaches
//!   Python as `PanicException`, a `BaseException` that `except Exception` does not catch.)

use numpy::ndarray::{ArrayD, Dimension, IxDyn};
use numpy::{
    Element, PyArrayDyn, PyArrayMethods, PyReadwriteArrayDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::errors;

/// An integer type an argument is converted to, with numpy's name for it.
pub trait Int: Copy + TryFrom<i128> {
    /// numpy's name of the type (`uint8`).
    const NAME: &'static str;
}

impl Int for u8 {
    const NAME: &'static str = "uint8";
}

impl Int for i64 {
    const NAME: &'static str = "int64";
}

/// The integer array argument `name` as `T`s (see the module docs).
pub fn ints<T: Int>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<ArrayD<T>> {
    let arr = if obj.is_instance_of::<PyUntypedArray>() {
        obj.clone()
    } else {
        obj.py()
            .import("numpy")?
            .call_method1("asarray", (obj,))
            .map_err(|e| errors::value(format!("{name} must be an integer array: {e}")))?
    };
    let dtype = arr.getattr("dtype")?.str()?.to_string();
    macro_rules! from {
        ($($s:ty),*) => {
            $(
                if let Ok(a) = arr.cast::<PyArrayDyn<$s>>() {
                    return convert::<$s, T>(a, name, &dtype);
                }
            )*
        };
    }
    from!(u8, i64, i8, i16, u16, i32, u32, u64);
    Err(errors::value(format!(
        "{name} must be an integer array, not {dtype}"
    )))
}

fn convert<S, T>(a: &Bound<'_, PyArrayDyn<S>>, name: &str, dtype: &str) -> PyResult<ArrayD<T>>
where
    S: Element + Copy + Into<i128>,
    T: Int,
{
    let r = a
        .try_readonly()
        .map_err(|e| errors::value(format!("{name}: {e}")))?;
    let v = r.as_array();
    let mut out = Vec::with_capacity(v.len());
    for (ix, &x) in v.indexed_iter() {
        let x: i128 = x.into();
        let t = T::try_from(x).map_err(|_| {
            errors::value(format!(
                "{name}: {x} at {:?} (dtype {dtype}) does not fit in {}",
                ix.slice(),
                T::NAME
            ))
        })?;
        out.push(t);
    }
    ArrayD::from_shape_vec(IxDyn(v.shape()), out).map_err(|e| errors::value(e.to_string()))
}

/// The caller's array `name` to write `shape` float64 values into (see the module docs).
pub fn out_f64<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    shape: &[usize],
) -> PyResult<PyReadwriteArrayDyn<'py, f64>> {
    let Ok(u) = obj.cast::<PyUntypedArray>() else {
        let t = obj.get_type().name()?;
        return Err(errors::value(format!(
            "{name} must be a float64 array, not {t}"
        )));
    };
    let Ok(a) = obj.cast::<PyArrayDyn<f64>>() else {
        let dtype = u.dtype().str()?.to_string();
        return Err(errors::value(format!(
            "{name} must be a float64 array, not {dtype}"
        )));
    };
    let rw = a.try_readwrite().map_err(|e| match e {
        numpy::BorrowError::NotWriteable => errors::value(format!(
            "{name}: the array is read-only (its flags.writeable is False)"
        )),
        e => errors::value(format!("{name}: {e}")),
    })?;
    if rw.shape() != shape {
        let want: Vec<String> = shape.iter().map(ToString::to_string).collect();
        return Err(errors::value(format!(
            "{name} must have shape ({}), not {:?}",
            want.join(", "),
            rw.shape()
        )));
    }
    if !rw.is_c_contiguous() {
        return Err(errors::value(format!(
            "{name} must be C-contiguous (numpy.ascontiguousarray makes a copy that is)"
        )));
    }
    Ok(rw)
}
