//! What the integration tests share: each behaviour is checked for
//! `f32` and `f64`, with tolerances scaled to the type.
#![allow(dead_code)]

use safb_core::Real;

/// A float type under test, with the unit roundoff the tolerances scale with.
pub trait Float: Real + core::fmt::Debug + core::fmt::Display {
    /// Machine epsilon of the type, as f64.
    const EPS: f64;
    fn f(x: f64) -> Self;
    fn to(self) -> f64;
}

impl Float for f32 {
    const EPS: f64 = f32::EPSILON as f64;
    #[allow(clippy::cast_possible_truncation)] // the f32 nearest x
    fn f(x: f64) -> Self {
        x as f32
    }
    fn to(self) -> f64 {
        f64::from(self)
    }
}

impl Float for f64 {
    const EPS: f64 = f64::EPSILON;
    fn f(x: f64) -> Self {
        x
    }
    fn to(self) -> f64 {
        self
    }
}

/// Runs a generic test body for both scalars.
#[macro_export]
macro_rules! for_both_floats {
    ($name:ident) => {
        mod $name {
            #[test]
            fn f32() {
                super::$name::<f32>();
            }
            #[test]
            fn f64() {
                super::$name::<f64>();
            }
        }
    };
}
