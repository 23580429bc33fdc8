//! Hand-written declarations for IPOPT 3.11's C interface (`coin/IpStdCInterface.h`).
//! In 3.11 `Bool` is `int` and option keywords are non-const `char*`.
#![allow(non_snake_case)]

use std::os::raw::{c_char, c_int, c_void};

pub type Index = c_int;
pub type Int = c_int;
pub type Number = f64;
pub type Bool = c_int;
pub type UserDataPtr = *mut c_void;

/// Opaque `struct IpoptProblemInfo`.
#[repr(C)]
pub struct IpoptProblemInfo {
    _private: [u8; 0],
}
pub type IpoptProblem = *mut IpoptProblemInfo;

pub type EvalFCb = unsafe extern "C" fn(Index, *mut Number, Bool, *mut Number, UserDataPtr) -> Bool;
pub type EvalGradFCb =
    unsafe extern "C" fn(Index, *mut Number, Bool, *mut Number, UserDataPtr) -> Bool;
pub type EvalGCb =
    unsafe extern "C" fn(Index, *mut Number, Bool, Index, *mut Number, UserDataPtr) -> Bool;
pub type EvalJacGCb = unsafe extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Index,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    UserDataPtr,
) -> Bool;
pub type EvalHCb = unsafe extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Number,
    Index,
    *mut Number,
    Bool,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    UserDataPtr,
) -> Bool;
pub type IntermediateCb = unsafe extern "C" fn(
    Index,  // alg_mod: 0 regular, 1 restoration
    Index,  // iter_count
    Number, // obj_value
    Number, // inf_pr
    Number, // inf_du
    Number, // mu
    Number, // d_norm
    Number, // regularization_size
    Number, // alpha_du
    Number, // alpha_pr
    Index,  // ls_trials
    UserDataPtr,
) -> Bool;

extern "C" {
    pub fn CreateIpoptProblem(
        n: Index,
        x_L: *mut Number,
        x_U: *mut Number,
        m: Index,
        g_L: *mut Number,
        g_U: *mut Number,
        nele_jac: Index,
        nele_hess: Index,
        index_style: Index,
        eval_f: Option<EvalFCb>,
        eval_g: Option<EvalGCb>,
        eval_grad_f: Option<EvalGradFCb>,
        eval_jac_g: Option<EvalJacGCb>,
        eval_h: Option<EvalHCb>,
    ) -> IpoptProblem;
    pub fn FreeIpoptProblem(ipopt_problem: IpoptProblem);
    pub fn AddIpoptStrOption(p: IpoptProblem, keyword: *mut c_char, val: *mut c_char) -> Bool;
    pub fn AddIpoptNumOption(p: IpoptProblem, keyword: *mut c_char, val: Number) -> Bool;
    pub fn AddIpoptIntOption(p: IpoptProblem, keyword: *mut c_char, val: Int) -> Bool;
    pub fn SetIntermediateCallback(p: IpoptProblem, cb: Option<IntermediateCb>) -> Bool;
    /// Returns `enum ApplicationReturnStatus` (an `int`).
    pub fn IpoptSolve(
        p: IpoptProblem,
        x: *mut Number,
        g: *mut Number,
        obj_val: *mut Number,
        mult_g: *mut Number,
        mult_x_L: *mut Number,
        mult_x_U: *mut Number,
        user_data: UserDataPtr,
    ) -> c_int;
}
