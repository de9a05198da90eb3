//! Fields given as expressions of position (`"-2.0 * y"`, `"1e6 *
//! exp(-((x - 0.5) / 0.05)^2)"`): parsed and checked once when the scene is
//! read, evaluated at each particle they select when it is built.

use crate::error::Error;
use exmex::prelude::*;

/// The coordinates an expression may name, by axis.
const COORDINATES: [&str; 3] = ["x", "y", "z"];

/// An expression of the coordinates (m) of a `D`-dimensional scene.
#[derive(Clone, Debug)]
pub(super) struct Expression {
    flat: FlatEx<f64>,
    /// The axis of each of its variables, in exmex's (alphabetical) order.
    axes: Vec<usize>,
    text: String,
    path: String,
}

impl Expression {
    /// Parse `text`, refusing a malformed one or one naming anything but
    /// the coordinates of a `d`-dimensional scene; `path` names the field.
    pub(super) fn parse(text: &str, d: usize, path: &str) -> Result<Self, Error> {
        let known = COORDINATES[..d].join(", ");
        let flat = FlatEx::<f64>::parse(text)
            .map_err(|e| Error::invalid(path, format!("cannot read `{text}` as an expression of {known}: {e}")))?;
        let axes = flat
            .var_names()
            .iter()
            .map(|v| {
                COORDINATES[..d].iter().position(|c| c == v).ok_or_else(|| {
                    Error::invalid(path, format!("`{text}` names `{v}`; a {d}-D scene's expressions know {known} (m)"))
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { flat, axes, text: text.into(), path: path.into() })
    }

    /// Each of `texts`, its field `path[k]`.
    pub(super) fn parse_all(texts: &[String], d: usize, path: &str) -> Result<Vec<Self>, Error> {
        texts.iter().enumerate().map(|(k, t)| Self::parse(t, d, &format!("{path}[{k}]"))).collect()
    }

    /// The value at position `x`; not finite is an error naming the field
    /// and the position.
    pub(super) fn at(&self, x: &[f64]) -> Result<f64, Error> {
        let where_ = || x.iter().map(|c| format!("{c}")).collect::<Vec<_>>().join(", ");
        match self.eval(x) {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(Error::invalid(&self.path, format!("`{}` is {v} at ({})", self.text, where_()))),
            Err(e) => Err(Error::invalid(&self.path, format!("`{}` at ({}): {e}", self.text, where_()))),
        }
    }

    /// The value at `x`, NaN where it cannot be evaluated (for the
    /// difference quotients taken near a particle already checked by [`Self::at`]).
    pub(super) fn value(&self, x: &[f64]) -> f64 {
        self.eval(x).unwrap_or(f64::NAN)
    }

    fn eval(&self, x: &[f64]) -> exmex::ExResult<f64> {
        let vars: Vec<f64> = self.axes.iter().map(|&a| x[a]).collect();
        self.flat.eval(&vars)
    }
}
