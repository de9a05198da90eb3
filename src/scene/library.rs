//! A program's own laws and couplings, named in scenes.

use crate::coupling::CouplingPass;
use crate::error::Error;
use crate::kernel::Kernel;
use crate::material::Constitutive;
use crate::math::{Dim, Vector};
use crate::particles::Scheme;
use crate::shape::ShapeFn;
use crate::sim::SimulationBuilder;
use nalgebra::Const;

/// Where the `custom` materials of a scene come from: a program that links
/// mpmsph implements this for its own constitutive laws and passes it to
/// [`Scene::build_with`](super::Scene::build_with). The law is chosen at run time by name and then
/// fixed in the types like a built-in one (no virtual call per particle).
///
/// ```
/// use mpmsph::prelude::*;
/// use mpmsph::scene::{MaterialLibrary, NewBody};
/// /// A library with one law, "hooke": linear elasticity under another name.
/// struct Mine;
/// impl MaterialLibrary for Mine {
///     fn add_body<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
///         &self,
///         name: &str,
///         body: NewBody<'_, D, K, S>,
///     ) -> Result<(), Error>
///     where
///         Const<D>: Dim<D>,
///     {
///         match name {
///             "hooke" => {
///                 let m = LinearElastic::plane_strain(body.param("young")?, body.param("poisson")?)?;
///                 body.fill_with(m)
///             }
///             _ => Err(body.unknown(&["hooke"])),
///         }
///     }
/// }
/// ```
pub trait MaterialLibrary {
    /// Add `body` with the library's law `name` (parameters from
    /// [`NewBody::param`]); an unknown name is [`NewBody::unknown`].
    fn add_body<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        name: &str,
        body: NewBody<'_, D, K, S>,
    ) -> Result<(), Error>
    where
        Const<D>: Dim<D>;

    /// The library's coupling named `name` (a scene's `numerics.coupling`),
    /// or `None` if it has none of that name; the built-in couplings are
    /// looked up after the library's. Made with [`crate::coupling::boxed`].
    fn coupling<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        name: &str,
    ) -> Option<Box<dyn CouplingPass<D, K, S>>> {
        let _ = name;
        None
    }

    /// The names [`MaterialLibrary::coupling`] knows, listed in the error
    /// for an unknown coupling.
    fn coupling_names(&self) -> &[&str] {
        &[]
    }
}

/// A [`MaterialLibrary`] seen at one dimension, kernel and shape function:
/// a trait object, so that the scene's path to a simulation is compiled
/// once, in this crate, whatever library a program passes (a generic path
/// would make every program that has a library compile the solver again).
pub(super) trait Hooks<const D: usize, K: Kernel<D>, S: ShapeFn<D>> {
    /// [`MaterialLibrary::add_body`].
    fn add_body(&self, name: &str, body: NewBody<'_, D, K, S>) -> Result<(), Error>;
    /// [`MaterialLibrary::coupling`].
    fn coupling(&self, name: &str) -> Option<Box<dyn CouplingPass<D, K, S>>>;
    /// [`MaterialLibrary::coupling_names`].
    fn coupling_names(&self) -> &[&str];
}

/// A library behind [`Hooks`].
pub(super) struct Hooked<'a, L>(pub(super) &'a L);

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>, L: MaterialLibrary> Hooks<D, K, S> for Hooked<'_, L>
where
    Const<D>: Dim<D>,
{
    fn add_body(&self, name: &str, body: NewBody<'_, D, K, S>) -> Result<(), Error> {
        self.0.add_body(name, body)
    }
    fn coupling(&self, name: &str) -> Option<Box<dyn CouplingPass<D, K, S>>> {
        self.0.coupling(name)
    }
    fn coupling_names(&self) -> &[&str] {
        self.0.coupling_names()
    }
}

/// The library of a program with no laws of its own: `custom` materials are refused.
pub struct BuiltinMaterials;

impl MaterialLibrary for BuiltinMaterials {
    fn add_body<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        _: &str,
        body: NewBody<'_, D, K, S>,
    ) -> Result<(), Error>
    where
        Const<D>: Dim<D>,
    {
        Err(body.unknown(&[]))
    }
}

/// A body of a scene waiting for its material: its particles, spacing,
/// density and schemes are fixed by the scene; [`NewBody::fill_with`] gives it a law.
pub struct NewBody<'a, const D: usize, K: Kernel<D>, S: ShapeFn<D>> {
    pub(super) builder: &'a mut SimulationBuilder<D, K, S>,
    pub(super) points: &'a [Vector<D>],
    pub(super) fractions: &'a [f64],
    pub(super) spacing: f64,
    pub(super) density: f64,
    pub(super) params: &'a std::collections::BTreeMap<String, f64>,
    pub(super) scheme_at: &'a dyn Fn(&Vector<D>) -> Scheme,
    pub(super) path: String,
    pub(super) name: &'a str,
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> NewBody<'_, D, K, S> {
    /// A parameter of the material; an error naming the material if absent.
    pub fn param(&self, key: &str) -> Result<f64, Error> {
        self.params.get(key).copied().ok_or_else(|| {
            let have: Vec<&String> = self.params.keys().collect();
            Error::invalid(format!("{}.params.{key}", self.path), format!("`{}` needs it (given: {have:?})", self.name))
        })
    }
    /// Where the material is defined in the scene (`materials.NAME`).
    pub fn path(&self) -> &str {
        &self.path
    }
    /// The error for a law the library does not have, listing those it has.
    pub fn unknown(&self, known: &[&str]) -> Error {
        Error::invalid(
            format!("{}.name", self.path),
            format!(
                "custom model `{}` is not known to this program (known: {known:?}); a program that links mpmsph provides its own through Scene::build_with",
                self.name
            ),
        )
    }
    /// Fill the body with particles of `material`.
    pub fn fill_with<M: Constitutive<D>>(self, material: M) -> Result<(), Error> {
        self.builder
            .body_with_fractions(self.points, self.fractions, self.spacing, self.density, material, self.scheme_at)
            .map(|_| ())
    }
}
