//! Vectors, tensors and the per-dimension facts generic code cannot state.
//!
//! Everything in mpmsph is written once, for `const D: usize`, over nalgebra's
//! stack-allocated `SVector<f64, D>` and `SMatrix<f64, D, D>`. A few dense
//! operations (determinant, symmetric eigen-decomposition) need nalgebra
//! dimension bounds that a bare `const D` cannot prove; they live behind the
//! sealed [`Dim`] trait, implemented for `Const<1>`, `Const<2>` and `Const<3>`.
//! The same trait carries per-dimension sizes as typenum types (3^D stencil
//! nodes, D(D+1)/2 independent stress components), which stable Rust cannot
//! compute from `D` itself.

use nalgebra::Const;
use typenum::Unsigned;

/// A point or vector in `D` dimensions.
pub type Vector<const D: usize> = nalgebra::SVector<f64, D>;
/// A `D`×`D` tensor (stress, strain, velocity gradient).
pub type Matrix<const D: usize> = nalgebra::SMatrix<f64, D, D>;

mod sealed {
    pub trait Sealed {}
}

/// Dense per-dimension operations and sizes; implemented for `Const<1>`, `Const<2>`, `Const<3>`.
///
/// Generic code that needs these writes `where Const<D>: Dim<D>`.
pub trait Dim<const D: usize>: sealed::Sealed {
    /// Number of grid nodes in a quadratic-width (3 per axis) stencil: 3^D.
    type Stencil: Unsigned;
    /// Number of independent components of a symmetric tensor: D(D+1)/2.
    type SymComponents: Unsigned;
    /// Determinant.
    fn det(m: &Matrix<D>) -> f64;
    /// Eigen-decomposition `m = Q diag(λ) Qᵀ` of a symmetric tensor; returns `(λ, Q)`.
    fn sym_eigen(m: &Matrix<D>) -> (Vector<D>, Matrix<D>);
    /// The positive part `Q diag(max(λ, 0)) Qᵀ` of a symmetric tensor (its
    /// tensions alone): in closed form in 1-D and 2-D, from the
    /// eigen-decomposition in 3-D.
    fn positive_part(m: &Matrix<D>) -> Matrix<D>;
}

/// The positive part by eigen-decomposition (any dimension nalgebra can decompose).
fn positive_part_by_eigen<const D: usize>(l: Vector<D>, q: Matrix<D>) -> Matrix<D> {
    q * Matrix::from_diagonal(&l.map(|x| x.max(0.0))) * q.transpose()
}

/// max(σ, 0).
fn positive_part_1(m: &Matrix<1>) -> Matrix<1> {
    m.map(|x| x.max(0.0))
}

/// The 2-D positive part without eigenvectors: with λ₁,₂ = m̄ ± ρ
/// (m̄ the mean of the diagonal, ρ the radius of Mohr's circle), it is m
/// itself when λ₂ ≥ 0, zero when λ₁ ≤ 0, and otherwise λ₁ n₁n₁ᵀ with the
/// projector n₁n₁ᵀ = (m − λ₂I)/(λ₁ − λ₂). Here λ₁ > 0 > λ₂ gives ρ > |m̄|,
/// so the division is by the larger of the two and well conditioned.
fn positive_part_2(m: &Matrix<2>) -> Matrix<2> {
    let mean = 0.5 * (m[(0, 0)] + m[(1, 1)]);
    let rho = (0.5 * (m[(0, 0)] - m[(1, 1)])).hypot(m[(0, 1)]);
    let (l1, l2) = (mean + rho, mean - rho);
    if l2 >= 0.0 {
        *m
    } else if l1 <= 0.0 {
        Matrix::zeros()
    } else {
        (m - Matrix::identity() * l2) * (l1 / (2.0 * rho))
    }
}

/// 3-D: from the eigen-decomposition.
fn positive_part_3(m: &Matrix<3>) -> Matrix<3> {
    let (l, q) = <Const<3> as Dim<3>>::sym_eigen(m);
    positive_part_by_eigen(l, q)
}

macro_rules! impl_dim {
    ($($d:literal => $stencil:ty, $sym:ty, $positive:ident);*) => {$(
        impl sealed::Sealed for Const<$d> {}
        impl Dim<$d> for Const<$d> {
            type Stencil = $stencil;
            type SymComponents = $sym;
            #[inline]
            fn det(m: &Matrix<$d>) -> f64 {
                m.determinant()
            }
            fn sym_eigen(m: &Matrix<$d>) -> (Vector<$d>, Matrix<$d>) {
                let e = m.symmetric_eigen();
                (e.eigenvalues, e.eigenvectors)
            }
            #[inline]
            fn positive_part(m: &Matrix<$d>) -> Matrix<$d> {
                $positive(m)
            }
        }
    )*};
}
impl_dim!(
    1 => typenum::U3, typenum::U1, positive_part_1;
    2 => typenum::U9, typenum::U3, positive_part_2;
    3 => typenum::U27, typenum::U6, positive_part_3
);

/// 3^D: the largest number of nodes a shape function with support below 1.5 cells may touch.
pub fn stencil_len<const D: usize>() -> usize
where
    Const<D>: Dim<D>,
{
    <<Const<D> as Dim<D>>::Stencil as Unsigned>::USIZE
}

/// D(D+1)/2: the number of independent components of a symmetric tensor.
pub fn sym_len<const D: usize>() -> usize
where
    Const<D>: Dim<D>,
{
    <<Const<D> as Dim<D>>::SymComponents as Unsigned>::USIZE
}

/// The independent components of a symmetric tensor in Voigt order
/// (xx, yy, zz, yz, xz, xy; reduced to the dimension), with their names.
pub fn sym_components<const D: usize>(m: &Matrix<D>) -> Vec<(String, f64)>
where
    Const<D>: Dim<D>,
{
    const AXES: [char; 3] = ['x', 'y', 'z'];
    let mut out = Vec::with_capacity(sym_len::<D>());
    for i in 0..D {
        out.push((format!("{}{}", AXES[i], AXES[i]), m[(i, i)]));
    }
    for i in (0..D).rev() {
        for j in (0..i).rev() {
            out.push((format!("{}{}", AXES[j], AXES[i]), m[(j, i)]));
        }
    }
    out
}

/// Symmetric part ½(A + Aᵀ).
#[inline]
pub fn sym<const D: usize>(a: &Matrix<D>) -> Matrix<D> {
    (a + a.transpose()) * 0.5
}

/// Double contraction A : B = Σᵢⱼ AᵢⱼBᵢⱼ.
#[inline]
pub fn ddot<const D: usize>(a: &Matrix<D>, b: &Matrix<D>) -> f64 {
    a.component_mul(b).sum()
}

/// von Mises equivalent stress of an in-plane (or 1-D, or 3-D) stress tensor,
/// with the out-of-plane normal stress `szz` given separately in 2-D.
pub fn von_mises<const D: usize>(s: &Matrix<D>, szz: f64) -> f64 {
    von_mises_3(&full_stress(s, szz))
}

/// The 3×3 stress of a D-dimensional one: zero-padded, with the
/// out-of-plane normal stress `szz` in 2-D.
pub fn full_stress<const D: usize>(s: &Matrix<D>, szz: f64) -> nalgebra::Matrix3<f64> {
    let mut full = nalgebra::Matrix3::<f64>::zeros();
    for i in 0..D {
        for j in 0..D {
            full[(i, j)] = s[(i, j)];
        }
    }
    if D == 2 {
        full[(2, 2)] = szz;
    }
    full
}

/// von Mises equivalent stress √(3/2 s:s) of a 3×3 stress.
pub fn von_mises_3(full: &nalgebra::Matrix3<f64>) -> f64 {
    let dev = full - nalgebra::Matrix3::identity() * (full.trace() / 3.0);
    (1.5 * dev.component_mul(&dev).sum()).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn sizes_follow_the_dimension() {
        assert_eq!((stencil_len::<1>(), sym_len::<1>()), (3, 1));
        assert_eq!((stencil_len::<2>(), sym_len::<2>()), (9, 3));
        assert_eq!((stencil_len::<3>(), sym_len::<3>()), (27, 6));
        let names: Vec<String> = sym_components(&Matrix::<3>::identity()).into_iter().map(|(n, _)| n).collect();
        assert_eq!(names, ["xx", "yy", "zz", "yz", "xz", "xy"]);
    }

    #[test]
    fn eigen_reconstructs_symmetric_tensor() {
        let m = Matrix::<3>::new(2.0, 0.5, -0.3, 0.5, 1.0, 0.2, -0.3, 0.2, -1.0);
        let (l, q) = <Const<3> as Dim<3>>::sym_eigen(&m);
        let back = q * Matrix::<3>::from_diagonal(&l) * q.transpose();
        assert_relative_eq!(back, m, epsilon = 1e-13);
        assert_relative_eq!(<Const<3> as Dim<3>>::det(&m), m.determinant(), epsilon = 1e-14);
    }

    /// The closed forms against the eigen-decomposition, over tensors with
    /// two, one and no tensions, and a nearly isotropic one.
    #[test]
    fn positive_part_matches_the_eigen_decomposition() {
        fn check<const D: usize>(m: Matrix<D>)
        where
            Const<D>: Dim<D>,
        {
            let (l, q) = <Const<D> as Dim<D>>::sym_eigen(&m);
            let scale = m.norm().max(1e-300);
            assert_relative_eq!(
                <Const<D> as Dim<D>>::positive_part(&m),
                positive_part_by_eigen(l, q),
                epsilon = 1e-14 * scale
            );
        }
        for (a, b, c) in [
            (2.0, 1.0, 0.5),
            (2.0, -1.0, 0.5),
            (-2.0, -1.0, 0.3),
            (0.3, -0.1, 1.0),
            (1.0, 1.0 + 1e-12, 1e-13),
            (0.0, 0.0, 0.0),
        ] {
            check(Matrix::<2>::new(a, c, c, b));
            check(Matrix::<1>::new(a));
            check(Matrix::<1>::new(b));
            check(Matrix::<3>::new(a, c, 0.1, c, b, -0.2, 0.1, -0.2, a - b));
        }
    }

    #[test]
    fn von_mises_of_uniaxial_stress_is_its_magnitude() {
        let mut s = Matrix::<2>::zeros();
        s[(1, 1)] = 3.0;
        assert_relative_eq!(von_mises(&s, 0.0), 3.0, epsilon = 1e-14);
        let s1 = Matrix::<1>::new(-2.0);
        assert_relative_eq!(von_mises(&s1, 0.0), 2.0, epsilon = 1e-14);
    }
}
