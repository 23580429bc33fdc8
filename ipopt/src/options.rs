//! Options passed to IPOPT and the status it returns.

/// IPOPT settings used by [`crate::solve`] and [`crate::IpoptSolver`].
#[derive(Clone, Debug, PartialEq)]
pub struct IpoptOptions {
    /// IPOPT `tol` (scaled NLP error). Default `1e-9`, tight enough for a reference.
    pub tol: f64,
    /// IPOPT `max_iter`. Default 3000.
    pub max_iter: i32,
    /// IPOPT `print_level` (0 silent .. 12). Default 0. The banner is always suppressed.
    pub print_level: i32,
    /// IPOPT `mu_init`; `None` keeps IPOPT's default (0.1).
    pub mu_init: Option<f64>,
    /// With [`crate::IpoptSolver`]: start each solve after the first from the previous
    /// solve's multipliers (IPOPT `warm_start_init_point yes`). The primal start is the
    /// given one, or the previous solution when none is given. No effect on a first solve.
    pub warm_start: bool,
    /// Further IPOPT options as `(keyword, value)`; the value's type must be the option's
    /// type in IPOPT (e.g. `("bound_relax_factor".into(), 0.0.into())`).
    pub extra: Vec<(String, OptionValue)>,
}

/// A typed IPOPT option value (IPOPT rejects a value of the wrong type).
#[derive(Clone, Debug, PartialEq)]
pub enum OptionValue {
    Str(String),
    Int(i32),
    Num(f64),
}

impl From<&str> for OptionValue {
    fn from(v: &str) -> Self {
        OptionValue::Str(v.to_string())
    }
}
impl From<String> for OptionValue {
    fn from(v: String) -> Self {
        OptionValue::Str(v)
    }
}
impl From<i32> for OptionValue {
    fn from(v: i32) -> Self {
        OptionValue::Int(v)
    }
}
impl From<f64> for OptionValue {
    fn from(v: f64) -> Self {
        OptionValue::Num(v)
    }
}

impl Default for IpoptOptions {
    fn default() -> Self {
        IpoptOptions {
            tol: 1e-9,
            max_iter: 3000,
            print_level: 0,
            mu_init: None,
            warm_start: false,
            extra: Vec::new(),
        }
    }
}

/// IPOPT's `ApplicationReturnStatus`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IpoptStatus {
    SolveSucceeded,
    SolvedToAcceptableLevel,
    InfeasibleProblemDetected,
    SearchDirectionBecomesTooSmall,
    DivergingIterates,
    UserRequestedStop,
    FeasiblePointFound,
    MaximumIterationsExceeded,
    RestorationFailed,
    ErrorInStepComputation,
    MaximumCpuTimeExceeded,
    NotEnoughDegreesOfFreedom,
    InvalidProblemDefinition,
    InvalidOption,
    InvalidNumberDetected,
    UnrecoverableException,
    NonIpoptExceptionThrown,
    InsufficientMemory,
    InternalError,
    /// A code this binding does not know.
    Other(i32),
}

impl IpoptStatus {
    /// Maps the C enum value.
    pub fn from_code(code: i32) -> Self {
        use IpoptStatus::*;
        match code {
            0 => SolveSucceeded,
            1 => SolvedToAcceptableLevel,
            2 => InfeasibleProblemDetected,
            3 => SearchDirectionBecomesTooSmall,
            4 => DivergingIterates,
            5 => UserRequestedStop,
            6 => FeasiblePointFound,
            -1 => MaximumIterationsExceeded,
            -2 => RestorationFailed,
            -3 => ErrorInStepComputation,
            -4 => MaximumCpuTimeExceeded,
            -10 => NotEnoughDegreesOfFreedom,
            -11 => InvalidProblemDefinition,
            -12 => InvalidOption,
            -13 => InvalidNumberDetected,
            -100 => UnrecoverableException,
            -101 => NonIpoptExceptionThrown,
            -102 => InsufficientMemory,
            -199 => InternalError,
            c => Other(c),
        }
    }

    /// `SolveSucceeded` or `SolvedToAcceptableLevel`.
    pub fn is_success(&self) -> bool {
        matches!(self, IpoptStatus::SolveSucceeded | IpoptStatus::SolvedToAcceptableLevel)
    }
}
