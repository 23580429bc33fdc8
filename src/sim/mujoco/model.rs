//! A small safe wrapper over MuJoCo: a model loaded from MJCF (file or string) and a simulation
//! owning its data. Every array is exposed as a slice sized from the model, so indexing errors
//! are Rust panics instead of memory corruption.
use super::ffi;
use std::ffi::{CStr, CString};
use std::fmt;
use std::os::raw::c_char;

/// A failure from MuJoCo or from a lookup, with MuJoCo's own text where there is one.
#[derive(Debug, Clone, PartialEq)]
pub struct MjError(pub String);

impl fmt::Display for MjError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for MjError {}

/// MuJoCo's library version, e.g. 222 for 2.2.2.
pub fn version() -> i32 {
    unsafe { ffi::mj_version() }
}

/// Kinds of named objects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjKind {
    /// A body.
    Body,
    /// A joint.
    Joint,
    /// A geom (collision or visual shape).
    Geom,
    /// A site (a marked frame on a body).
    Site,
    /// An actuator.
    Actuator,
    /// A sensor.
    Sensor,
}

impl ObjKind {
    fn code(self) -> i32 {
        match self {
            ObjKind::Body => ffi::OBJ_BODY,
            ObjKind::Joint => ffi::OBJ_JOINT,
            ObjKind::Geom => ffi::OBJ_GEOM,
            ObjKind::Site => ffi::OBJ_SITE,
            ObjKind::Actuator => ffi::OBJ_ACTUATOR,
            ObjKind::Sensor => ffi::OBJ_SENSOR,
        }
    }
}

/// A compiled MuJoCo model.
pub struct Model {
    ptr: *mut ffi::mjModel,
}

// The model is immutable after loading and MuJoCo keeps no thread-local state on it.
unsafe impl Send for Model {}

fn loaded(ptr: *mut ffi::mjModel, err: &[c_char]) -> Result<Model, MjError> {
    if ptr.is_null() {
        let text = unsafe { CStr::from_ptr(err.as_ptr()) }.to_string_lossy().into_owned();
        Err(MjError(format!("MuJoCo could not load the model: {}", text.trim())))
    } else {
        Ok(Model { ptr })
    }
}

impl Model {
    /// Loads MJCF from a file.
    pub fn from_xml_file(path: &std::path::Path) -> Result<Model, MjError> {
        let cpath = CString::new(path.to_string_lossy().as_bytes())
            .map_err(|_| MjError(format!("model path {} contains a NUL byte", path.display())))?;
        let mut err = vec![0 as c_char; 1000];
        let ptr = unsafe { ffi::mj_loadXML(cpath.as_ptr(), std::ptr::null(), err.as_mut_ptr(), err.len() as i32) };
        loaded(ptr, &err)
    }

    /// Loads MJCF held in a string (through MuJoCo's virtual file system).
    pub fn from_xml_str(xml: &str) -> Result<Model, MjError> {
        let cxml = CString::new(xml).map_err(|_| MjError("MJCF text contains a NUL byte".into()))?;
        let mut err = vec![0 as c_char; 1000];
        let ptr = unsafe { ffi::lm_load_xml_string(cxml.as_ptr(), err.as_mut_ptr(), err.len() as i32) };
        loaded(ptr, &err)
    }

    /// Number of position coordinates (length of `qpos`).
    pub fn nq(&self) -> usize {
        unsafe { ffi::lm_nq(self.ptr) as usize }
    }
    /// Number of degrees of freedom (length of `qvel`).
    pub fn nv(&self) -> usize {
        unsafe { ffi::lm_nv(self.ptr) as usize }
    }
    /// Number of actuators (length of `ctrl`).
    pub fn nu(&self) -> usize {
        unsafe { ffi::lm_nu(self.ptr) as usize }
    }
    /// Number of bodies, the world body included.
    pub fn nbody(&self) -> usize {
        unsafe { ffi::lm_nbody(self.ptr) as usize }
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        unsafe { ffi::lm_njnt(self.ptr) as usize }
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        unsafe { ffi::lm_ngeom(self.ptr) as usize }
    }
    /// Number of sites.
    pub fn nsite(&self) -> usize {
        unsafe { ffi::lm_nsite(self.ptr) as usize }
    }
    /// Number of sensors (not of `sensordata` entries; see [`Model::sensor_span`]).
    pub fn nsensor(&self) -> usize {
        unsafe { ffi::lm_nsensor(self.ptr) as usize }
    }
    /// Physics time step (s).
    pub fn timestep(&self) -> f64 {
        unsafe { ffi::lm_timestep(self.ptr) }
    }
    /// Gravitational acceleration, world frame (m/s^2).
    pub fn gravity(&self) -> [f64; 3] {
        let g = unsafe { std::slice::from_raw_parts(ffi::lm_gravity(self.ptr), 3) };
        [g[0], g[1], g[2]]
    }

    /// Id of a named object, or an error naming it.
    pub fn id(&self, kind: ObjKind, name: &str) -> Result<usize, MjError> {
        let cname = CString::new(name).map_err(|_| MjError(format!("name {name:?} contains a NUL byte")))?;
        let id = unsafe { ffi::mj_name2id(self.ptr, kind.code(), cname.as_ptr()) };
        if id < 0 {
            Err(MjError(format!("model has no {kind:?} named {name:?}")))
        } else {
            Ok(id as usize)
        }
    }

    fn ints(&self, p: *const i32, n: usize) -> &[i32] {
        unsafe { std::slice::from_raw_parts(p, n) }
    }
    fn reals(&self, p: *const f64, n: usize) -> &[f64] {
        unsafe { std::slice::from_raw_parts(p, n) }
    }
    /// Start of a joint's coordinates in `qpos`.
    pub fn jnt_qposadr(&self, joint: usize) -> usize {
        self.ints(unsafe { ffi::lm_jnt_qposadr(self.ptr) }, self.njnt())[joint] as usize
    }
    /// Start of a joint's degrees of freedom in `qvel`.
    pub fn jnt_dofadr(&self, joint: usize) -> usize {
        self.ints(unsafe { ffi::lm_jnt_dofadr(self.ptr) }, self.njnt())[joint] as usize
    }
    /// Joint range [lo, hi].
    pub fn jnt_range(&self, joint: usize) -> [f64; 2] {
        let r = self.reals(unsafe { ffi::lm_jnt_range(self.ptr) }, 2 * self.njnt());
        [r[2 * joint], r[2 * joint + 1]]
    }
    /// Body that owns a geom.
    pub fn geom_body(&self, geom: usize) -> usize {
        self.ints(unsafe { ffi::lm_geom_bodyid(self.ptr) }, self.ngeom())[geom] as usize
    }
    /// Root body of a body's kinematic tree (0 for the world and static bodies).
    pub fn body_root(&self, body: usize) -> usize {
        self.ints(unsafe { ffi::lm_body_rootid(self.ptr) }, self.nbody())[body] as usize
    }
    /// Mass of a body (kg).
    pub fn body_mass(&self, body: usize) -> f64 {
        self.reals(unsafe { ffi::lm_body_mass(self.ptr) }, self.nbody())[body]
    }
    /// Joint driven by an actuator (joint transmissions only).
    pub fn actuator_joint(&self, act: usize) -> usize {
        self.ints(unsafe { ffi::lm_actuator_trnid(self.ptr) }, 2 * self.nu())[2 * act] as usize
    }
    /// Control range [lo, hi] of an actuator.
    pub fn actuator_ctrlrange(&self, act: usize) -> [f64; 2] {
        let r = self.reals(unsafe { ffi::lm_actuator_ctrlrange(self.ptr) }, 2 * self.nu());
        [r[2 * act], r[2 * act + 1]]
    }
    /// First gear ratio of an actuator.
    pub fn actuator_gear(&self, act: usize) -> f64 {
        self.reals(unsafe { ffi::lm_actuator_gear(self.ptr) }, 6 * self.nu())[6 * act]
    }
    /// Address and size of a sensor's output in `sensordata`.
    pub fn sensor_span(&self, sensor: usize) -> (usize, usize) {
        let adr = self.ints(unsafe { ffi::lm_sensor_adr(self.ptr) }, self.nsensor())[sensor] as usize;
        let dim = self.ints(unsafe { ffi::lm_sensor_dim(self.ptr) }, self.nsensor())[sensor] as usize;
        (adr, dim)
    }
    fn nsensordata(&self) -> usize {
        unsafe { ffi::lm_nsensordata(self.ptr) as usize }
    }
}

impl Drop for Model {
    fn drop(&mut self) {
        unsafe { ffi::mj_deleteModel(self.ptr) }
    }
}

/// One detected contact.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    /// First geom of the pair.
    pub geom1: usize,
    /// Second geom of the pair.
    pub geom2: usize,
    /// Signed distance; negative is penetration.
    pub dist: f64,
    /// Contact point (midway between the two surfaces), world frame (m).
    pub pos: [f64; 3],
    /// Contact frame, rows; the first row is the normal (from geom1 to geom2).
    pub frame: [f64; 9],
}

/// A model together with its simulation state.
pub struct Simulation {
    model: Model,
    data: *mut ffi::mjData,
}

unsafe impl Send for Simulation {}

macro_rules! data_slice {
    ($name:ident, $name_mut:ident, $shim:ident, $len:expr) => {
        #[doc = concat!("`mjData.", stringify!($name), "`, its length from the model.")]
        pub fn $name(&self) -> &[f64] {
            let n = $len(&self.model);
            unsafe { std::slice::from_raw_parts(ffi::$shim(self.data), n) }
        }
        #[doc = concat!("`mjData.", stringify!($name), "`, writable.")]
        pub fn $name_mut(&mut self) -> &mut [f64] {
            let n = $len(&self.model);
            unsafe { std::slice::from_raw_parts_mut(ffi::$shim(self.data), n) }
        }
    };
}

impl Simulation {
    /// Allocates the data of a model and computes the derived quantities of its initial state.
    pub fn new(model: Model) -> Result<Simulation, MjError> {
        let data = unsafe { ffi::mj_makeData(model.ptr) };
        if data.is_null() {
            return Err(MjError("MuJoCo could not allocate mjData".into()));
        }
        let mut sim = Simulation { model, data };
        sim.forward();
        Ok(sim)
    }

    /// The simulated model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// Resets the state to the model's initial one (`mj_resetData`); derived quantities are not
    /// recomputed until [`Simulation::forward`] or a step.
    pub fn reset(&mut self) {
        unsafe { ffi::mj_resetData(self.model.ptr, self.data) }
    }
    /// One full physics step.
    pub fn step(&mut self) {
        unsafe { ffi::mj_step(self.model.ptr, self.data) }
    }
    /// First half of a step: positions, velocities, contacts, mass matrix and bias forces
    /// of the current state, before controls are read.
    pub fn step1(&mut self) {
        unsafe { ffi::mj_step1(self.model.ptr, self.data) }
    }
    /// Second half of a step: forces from the controls, constraint solve, integration.
    pub fn step2(&mut self) {
        unsafe { ffi::mj_step2(self.model.ptr, self.data) }
    }
    /// Recomputes every derived quantity of the current state without advancing time.
    pub fn forward(&mut self) {
        unsafe { ffi::mj_forward(self.model.ptr, self.data) }
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        unsafe { ffi::lm_time(self.data) }
    }
    /// Sum of MuJoCo's warning counters (bad qacc, full contact buffers, ...).
    pub fn warnings(&self) -> i32 {
        (0..ffi::NWARNING).map(|i| unsafe { ffi::lm_warning_count(self.data, i) }).sum()
    }

    data_slice!(qpos, qpos_mut, lm_qpos, Model::nq);
    data_slice!(qvel, qvel_mut, lm_qvel, Model::nv);
    data_slice!(qacc, qacc_mut, lm_qacc, Model::nv);
    data_slice!(ctrl, ctrl_mut, lm_ctrl, Model::nu);
    data_slice!(qfrc_bias, qfrc_bias_mut, lm_qfrc_bias, Model::nv);
    data_slice!(xfrc_applied, xfrc_applied_mut, lm_xfrc_applied, |m: &Model| 6 * m.nbody());
    data_slice!(sensordata, sensordata_mut, lm_sensordata, Model::nsensordata);

    fn vec3(&self, p: *mut f64, idx: usize, count: usize) -> [f64; 3] {
        assert!(idx < count, "index {idx} out of range {count}");
        let s = unsafe { std::slice::from_raw_parts(p.add(3 * idx), 3) };
        [s[0], s[1], s[2]]
    }
    fn mat3(&self, p: *mut f64, idx: usize, count: usize) -> [f64; 9] {
        assert!(idx < count, "index {idx} out of range {count}");
        let s = unsafe { std::slice::from_raw_parts(p.add(9 * idx), 9) };
        let mut out = [0.0; 9];
        out.copy_from_slice(s);
        out
    }
    /// Origin of a body frame, world frame (m).
    pub fn body_xpos(&self, body: usize) -> [f64; 3] {
        self.vec3(unsafe { ffi::lm_xpos(self.data) }, body, self.model.nbody())
    }
    /// Orientation of a body frame: rotation matrix body to world, row-major.
    pub fn body_xmat(&self, body: usize) -> [f64; 9] {
        self.mat3(unsafe { ffi::lm_xmat(self.data) }, body, self.model.nbody())
    }
    /// Orientation of a body frame: unit quaternion body to world, `[w, x, y, z]`.
    pub fn body_xquat(&self, body: usize) -> [f64; 4] {
        assert!(body < self.model.nbody());
        let s = unsafe { std::slice::from_raw_parts(ffi::lm_xquat(self.data).add(4 * body), 4) };
        [s[0], s[1], s[2], s[3]]
    }
    /// Centre of mass of a body's inertia.
    pub fn body_xipos(&self, body: usize) -> [f64; 3] {
        self.vec3(unsafe { ffi::lm_xipos(self.data) }, body, self.model.nbody())
    }
    /// Centre of mass of the subtree rooted at a body.
    pub fn subtree_com(&self, body: usize) -> [f64; 3] {
        self.vec3(unsafe { ffi::lm_subtree_com(self.data) }, body, self.model.nbody())
    }
    /// Position of a site, world frame (m).
    pub fn site_xpos(&self, site: usize) -> [f64; 3] {
        self.vec3(unsafe { ffi::lm_site_xpos(self.data) }, site, self.model.nsite())
    }
    /// Orientation of a site: rotation matrix site to world, row-major.
    pub fn site_xmat(&self, site: usize) -> [f64; 9] {
        self.mat3(unsafe { ffi::lm_site_xmat(self.data) }, site, self.model.nsite())
    }
    /// Centre of a geom (its frame origin), world frame (m).
    pub fn geom_xpos(&self, geom: usize) -> [f64; 3] {
        self.vec3(unsafe { ffi::lm_geom_xpos(self.data) }, geom, self.model.ngeom())
    }
    /// Position of a hinge or slide joint (its single `qpos` entry).
    pub fn joint_pos(&self, joint: usize) -> f64 {
        self.qpos()[self.model.jnt_qposadr(joint)]
    }
    /// Velocity of a hinge or slide joint.
    pub fn joint_vel(&self, joint: usize) -> f64 {
        self.qvel()[self.model.jnt_dofadr(joint)]
    }
    /// A sensor's current reading.
    pub fn sensor(&self, sensor: usize) -> &[f64] {
        let (adr, dim) = self.model.sensor_span(sensor);
        &self.sensordata()[adr..adr + dim]
    }

    /// Translational and rotational Jacobians (3 x nv each, row-major) of a site.
    pub fn jac_site(&self, site: usize, jacp: &mut [f64], jacr: &mut [f64]) {
        let nv = self.model.nv();
        assert!(site < self.model.nsite() && jacp.len() == 3 * nv && jacr.len() == 3 * nv);
        unsafe { ffi::mj_jacSite(self.model.ptr, self.data, jacp.as_mut_ptr(), jacr.as_mut_ptr(), site as i32) }
    }
    /// Jacobians of a body frame's origin and rotation.
    pub fn jac_body(&self, body: usize, jacp: &mut [f64], jacr: &mut [f64]) {
        let nv = self.model.nv();
        assert!(body < self.model.nbody() && jacp.len() == 3 * nv && jacr.len() == 3 * nv);
        unsafe { ffi::mj_jacBody(self.model.ptr, self.data, jacp.as_mut_ptr(), jacr.as_mut_ptr(), body as i32) }
    }
    /// Jacobian (3 x nv) of the centre of mass of a body's subtree.
    pub fn jac_subtree_com(&mut self, body: usize, jacp: &mut [f64]) {
        let nv = self.model.nv();
        assert!(body < self.model.nbody() && jacp.len() == 3 * nv);
        unsafe { ffi::mj_jacSubtreeCom(self.model.ptr, self.data, jacp.as_mut_ptr(), body as i32) }
    }
    /// Dense joint-space mass matrix (nv x nv, row-major).
    pub fn mass_matrix(&mut self, out: &mut [f64]) {
        let nv = self.model.nv();
        assert!(out.len() == nv * nv);
        unsafe { ffi::mj_fullM(self.model.ptr, out.as_mut_ptr(), ffi::lm_qM(self.data)) }
    }
    /// Number of contacts detected in the current state.
    pub fn ncon(&self) -> usize {
        unsafe { ffi::lm_ncon(self.data) as usize }
    }
    /// Contact `i` of the current state; panics unless `i < ncon()`.
    pub fn contact(&self, i: usize) -> Contact {
        assert!(i < self.ncon(), "contact {i} of {}", self.ncon());
        let mut c = Contact { geom1: 0, geom2: 0, dist: 0.0, pos: [0.0; 3], frame: [0.0; 9] };
        let (mut g1, mut g2) = (0i32, 0i32);
        unsafe {
            ffi::lm_contact(self.data, i as i32, &mut g1, &mut g2, &mut c.dist, c.pos.as_mut_ptr(), c.frame.as_mut_ptr())
        };
        c.geom1 = g1 as usize;
        c.geom2 = g2 as usize;
        c
    }
    /// Contact force and torque in the contact frame (normal first), from the last constraint solve.
    pub fn contact_force(&self, i: usize) -> [f64; 6] {
        assert!(i < self.ncon());
        let mut f = [0.0; 6];
        unsafe { ffi::mj_contactForce(self.model.ptr, self.data, i as i32, f.as_mut_ptr()) };
        f
    }
}

impl Drop for Simulation {
    fn drop(&mut self) {
        unsafe { ffi::mj_deleteData(self.data) }
    }
}
