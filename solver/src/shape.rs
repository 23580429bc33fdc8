//! Stage dimensions as the small dense kernels see them: known at run time ([`Dyn`]) or as
//! compile-time constants ([`Fixed`]), for which the kernels' loops unroll. The
//! per-stage steps are written once, generic over the shape, and instantiated for the small
//! shapes of robot models (the acados/HPIPM way of fixed-size stage blocks, without giving up
//! arbitrary sizes).

/// A stage's dimensions, as the kernels see them: [`Dyn`] at run time, or [`Fixed`] compile-time
/// constants, for which the small dense loops below unroll (no loop or bounds-check overhead
/// left on blocks of a few rows). One generic body per stage step, two kinds of instances.
pub(crate) trait Shape: Copy {
    fn nx(self) -> usize;
    fn nu(self) -> usize;
    /// state dimension of the next stage
    fn nx1(self) -> usize;
    #[inline(always)]
    fn nz(self) -> usize {
        self.nx() + self.nu()
    }
}

#[derive(Clone, Copy)]
pub(crate) struct Dyn {
    pub nx: usize,
    pub nu: usize,
    pub nx1: usize,
}

impl Shape for Dyn {
    #[inline(always)]
    fn nx(self) -> usize {
        self.nx
    }
    #[inline(always)]
    fn nu(self) -> usize {
        self.nu
    }
    #[inline(always)]
    fn nx1(self) -> usize {
        self.nx1
    }
}

/// Compile-time sizes: `NX` states, `NU` controls, `NX1` states at the next stage (`NX` inside the
/// horizon; 0 and no controls at the terminal stage, whose stationarity residuals run here too).
#[derive(Clone, Copy)]
pub(crate) struct Fixed<const NX: usize, const NU: usize, const NX1: usize>;

impl<const NX: usize, const NU: usize, const NX1: usize> Shape for Fixed<NX, NU, NX1> {
    #[inline(always)]
    fn nx(self) -> usize {
        NX
    }
    #[inline(always)]
    fn nu(self) -> usize {
        NU
    }
    #[inline(always)]
    fn nx1(self) -> usize {
        NX1
    }
}

/// Calls `$body` with `$shape` bound to the stage's [`Fixed`] shape when it is one of the small
/// ones with `nx_next == nx` (states 2..=6, controls 1..=3: the robots' stages) or a terminal
/// stage of 2..=6 states, else to [`Dyn`].
macro_rules! with_shape {
    ($nx:expr, $nu:expr, $nx1:expr, |$shape:ident| $body:expr) => {{
        let (nx, nu, nx1) = ($nx, $nu, $nx1);
        macro_rules! arm {
            ($a:literal, $b:literal) => {{
                let $shape = $crate::shape::Fixed::<$a, $b, $a>;
                $body
            }};
        }
        macro_rules! last {
            ($a:literal) => {{
                let $shape = $crate::shape::Fixed::<$a, 0, 0>;
                $body
            }};
        }
        match (nx, nu) {
            (2, 0) if nx1 == 0 => last!(2),
            (3, 0) if nx1 == 0 => last!(3),
            (4, 0) if nx1 == 0 => last!(4),
            (5, 0) if nx1 == 0 => last!(5),
            (6, 0) if nx1 == 0 => last!(6),
            _ if nx1 != nx => {
                let $shape = $crate::shape::Dyn { nx, nu, nx1 };
                $body
            }
            (2, 1) => arm!(2, 1),
            (2, 2) => arm!(2, 2),
            (3, 1) => arm!(3, 1),
            (3, 2) => arm!(3, 2),
            (3, 3) => arm!(3, 3),
            (4, 1) => arm!(4, 1),
            (4, 2) => arm!(4, 2),
            (4, 3) => arm!(4, 3),
            (5, 1) => arm!(5, 1),
            (5, 2) => arm!(5, 2),
            (5, 3) => arm!(5, 3),
            (6, 1) => arm!(6, 1),
            (6, 2) => arm!(6, 2),
            (6, 3) => arm!(6, 3),
            _ => {
                let $shape = $crate::shape::Dyn { nx, nu, nx1 };
                $body
            }
        }
    }};
}


pub(crate) use with_shape;

/// The width `nz` of a stage's row block, as the row kernels (`fold`) see it: [`DynWidth`] at
/// run time or [`Cols`] at compile time. The row kernels only need `nz`: unlike [`Shape`],
/// the terminal stage (no next state) gets a compile-time width too.
pub(crate) trait Width: Copy {
    fn nz(self) -> usize;
}

#[derive(Clone, Copy)]
pub(crate) struct DynWidth(pub usize);

impl Width for DynWidth {
    #[inline(always)]
    fn nz(self) -> usize {
        self.0
    }
}

#[derive(Clone, Copy)]
pub(crate) struct Cols<const NZ: usize>;

impl<const NZ: usize> Width for Cols<NZ> {
    #[inline(always)]
    fn nz(self) -> usize {
        NZ
    }
}

/// Calls `$body` with `$width` bound to [`Cols`] for the small widths (2..=9: the robots'
/// stages, states and controls together), else to [`DynWidth`].
macro_rules! with_width {
    ($nz:expr, |$width:ident| $body:expr) => {{
        macro_rules! arm {
            ($a:literal) => {{
                let $width = $crate::shape::Cols::<$a>;
                $body
            }};
        }
        match $nz {
            2 => arm!(2),
            3 => arm!(3),
            4 => arm!(4),
            5 => arm!(5),
            6 => arm!(6),
            7 => arm!(7),
            8 => arm!(8),
            9 => arm!(9),
            nz => {
                let $width = $crate::shape::DynWidth(nz);
                $body
            }
        }
    }};
}

pub(crate) use with_width;
