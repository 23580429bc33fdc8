//! Raw declarations: the MuJoCo 2.2.2 C API functions we call, plus the shim's field accessors
//! (`shim.c`). `mjModel` and `mjData` stay opaque on the Rust side.
#![allow(non_camel_case_types)]
use std::os::raw::{c_char, c_int};

#[repr(C)]
pub struct mjModel {
    _private: [u8; 0],
}
#[repr(C)]
pub struct mjData {
    _private: [u8; 0],
}

/// `mjtObj` values used with `mj_name2id`.
pub const OBJ_BODY: c_int = 1;
pub const OBJ_JOINT: c_int = 3;
pub const OBJ_GEOM: c_int = 5;
pub const OBJ_SITE: c_int = 6;
pub const OBJ_ACTUATOR: c_int = 18;
pub const OBJ_SENSOR: c_int = 19;
/// `mjNWARNING`: number of warning counters in `mjData`.
pub const NWARNING: c_int = 8;

extern "C" {
    pub fn mj_loadXML(filename: *const c_char, vfs: *const u8, error: *mut c_char, error_sz: c_int) -> *mut mjModel;
    pub fn mj_deleteModel(m: *mut mjModel);
    pub fn mj_makeData(m: *const mjModel) -> *mut mjData;
    pub fn mj_deleteData(d: *mut mjData);
    pub fn mj_resetData(m: *const mjModel, d: *mut mjData);
    pub fn mj_step(m: *const mjModel, d: *mut mjData);
    pub fn mj_step1(m: *const mjModel, d: *mut mjData);
    pub fn mj_step2(m: *const mjModel, d: *mut mjData);
    pub fn mj_forward(m: *const mjModel, d: *mut mjData);
    pub fn mj_name2id(m: *const mjModel, kind: c_int, name: *const c_char) -> c_int;
    pub fn mj_jacSite(m: *const mjModel, d: *const mjData, jacp: *mut f64, jacr: *mut f64, site: c_int);
    pub fn mj_jacBody(m: *const mjModel, d: *const mjData, jacp: *mut f64, jacr: *mut f64, body: c_int);
    pub fn mj_jacSubtreeCom(m: *const mjModel, d: *mut mjData, jacp: *mut f64, body: c_int);
    pub fn mj_fullM(m: *const mjModel, dst: *mut f64, qm: *const f64);
    pub fn mj_contactForce(m: *const mjModel, d: *const mjData, id: c_int, result: *mut f64);
    pub fn mj_version() -> c_int;

    pub fn lm_load_xml_string(xml: *const c_char, err: *mut c_char, errlen: c_int) -> *mut mjModel;
    pub fn lm_nq(m: *const mjModel) -> c_int;
    pub fn lm_nv(m: *const mjModel) -> c_int;
    pub fn lm_nu(m: *const mjModel) -> c_int;
    pub fn lm_nbody(m: *const mjModel) -> c_int;
    pub fn lm_njnt(m: *const mjModel) -> c_int;
    pub fn lm_ngeom(m: *const mjModel) -> c_int;
    pub fn lm_nsite(m: *const mjModel) -> c_int;
    pub fn lm_nsensor(m: *const mjModel) -> c_int;
    pub fn lm_nsensordata(m: *const mjModel) -> c_int;
    pub fn lm_timestep(m: *const mjModel) -> f64;
    pub fn lm_gravity(m: *const mjModel) -> *const f64;
    pub fn lm_jnt_qposadr(m: *const mjModel) -> *const c_int;
    pub fn lm_jnt_dofadr(m: *const mjModel) -> *const c_int;
    pub fn lm_jnt_range(m: *const mjModel) -> *const f64;
    pub fn lm_geom_bodyid(m: *const mjModel) -> *const c_int;
    pub fn lm_body_rootid(m: *const mjModel) -> *const c_int;
    pub fn lm_body_mass(m: *const mjModel) -> *const f64;
    pub fn lm_actuator_trnid(m: *const mjModel) -> *const c_int;
    pub fn lm_actuator_ctrlrange(m: *const mjModel) -> *const f64;
    pub fn lm_actuator_gear(m: *const mjModel) -> *const f64;
    pub fn lm_sensor_adr(m: *const mjModel) -> *const c_int;
    pub fn lm_sensor_dim(m: *const mjModel) -> *const c_int;

    pub fn lm_time(d: *const mjData) -> f64;
    pub fn lm_ncon(d: *const mjData) -> c_int;
    pub fn lm_warning_count(d: *const mjData, i: c_int) -> c_int;
    pub fn lm_qpos(d: *mut mjData) -> *mut f64;
    pub fn lm_qvel(d: *mut mjData) -> *mut f64;
    pub fn lm_qacc(d: *mut mjData) -> *mut f64;
    pub fn lm_ctrl(d: *mut mjData) -> *mut f64;
    pub fn lm_xfrc_applied(d: *mut mjData) -> *mut f64;
    pub fn lm_qfrc_bias(d: *mut mjData) -> *mut f64;
    pub fn lm_qM(d: *mut mjData) -> *mut f64;
    pub fn lm_xpos(d: *mut mjData) -> *mut f64;
    pub fn lm_xquat(d: *mut mjData) -> *mut f64;
    pub fn lm_xmat(d: *mut mjData) -> *mut f64;
    pub fn lm_xipos(d: *mut mjData) -> *mut f64;
    pub fn lm_subtree_com(d: *mut mjData) -> *mut f64;
    pub fn lm_site_xpos(d: *mut mjData) -> *mut f64;
    pub fn lm_site_xmat(d: *mut mjData) -> *mut f64;
    pub fn lm_geom_xpos(d: *mut mjData) -> *mut f64;
    pub fn lm_sensordata(d: *mut mjData) -> *mut f64;
    pub fn lm_contact(d: *const mjData, i: c_int, geom1: *mut c_int, geom2: *mut c_int, dist: *mut f64, pos: *mut f64, frame: *mut f64);
}
