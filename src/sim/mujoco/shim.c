/* Accessors for MuJoCo 2.2.2 struct fields, so the Rust side never hand-computes layouts. */
#include <mujoco/mujoco.h>
#include <stdlib.h>
#include <string.h>

/* Load an MJCF document held in memory through a heap-allocated virtual file system. */
mjModel* lm_load_xml_string(const char* xml, char* err, int errlen) {
  mjVFS* vfs = (mjVFS*)malloc(sizeof(mjVFS));
  if (!vfs) { strncpy(err, "out of memory for mjVFS", errlen); return NULL; }
  mj_defaultVFS(vfs);
  int len = (int)strlen(xml);
  const char* name = "lipmpc_model.xml";
  if (mj_makeEmptyFileVFS(vfs, name, len) != 0) {
    strncpy(err, "could not create virtual file", errlen);
    mj_deleteVFS(vfs); free(vfs); return NULL;
  }
  int i = mj_findFileVFS(vfs, name);
  memcpy(vfs->filedata[i], xml, len);
  mjModel* m = mj_loadXML(name, vfs, err, errlen);
  mj_deleteVFS(vfs);
  free(vfs);
  return m;
}

int lm_nq(const mjModel* m) { return m->nq; }
int lm_nv(const mjModel* m) { return m->nv; }
int lm_nu(const mjModel* m) { return m->nu; }
int lm_nbody(const mjModel* m) { return m->nbody; }
int lm_njnt(const mjModel* m) { return m->njnt; }
int lm_ngeom(const mjModel* m) { return m->ngeom; }
int lm_nsite(const mjModel* m) { return m->nsite; }
int lm_nsensor(const mjModel* m) { return m->nsensor; }
int lm_nsensordata(const mjModel* m) { return m->nsensordata; }
double lm_timestep(const mjModel* m) { return m->opt.timestep; }
const double* lm_gravity(const mjModel* m) { return m->opt.gravity; }
const int* lm_jnt_qposadr(const mjModel* m) { return m->jnt_qposadr; }
const int* lm_jnt_dofadr(const mjModel* m) { return m->jnt_dofadr; }
const double* lm_jnt_range(const mjModel* m) { return m->jnt_range; }
const int* lm_geom_bodyid(const mjModel* m) { return m->geom_bodyid; }
const int* lm_body_rootid(const mjModel* m) { return m->body_rootid; }
const double* lm_body_mass(const mjModel* m) { return m->body_mass; }
const int* lm_actuator_trnid(const mjModel* m) { return m->actuator_trnid; }
const double* lm_actuator_ctrlrange(const mjModel* m) { return m->actuator_ctrlrange; }
const double* lm_actuator_gear(const mjModel* m) { return m->actuator_gear; }
const int* lm_sensor_adr(const mjModel* m) { return m->sensor_adr; }
const int* lm_sensor_dim(const mjModel* m) { return m->sensor_dim; }

double lm_time(const mjData* d) { return d->time; }
int lm_ncon(const mjData* d) { return d->ncon; }
int lm_warning_count(const mjData* d, int i) { return d->warning[i].number; }
double* lm_qpos(mjData* d) { return d->qpos; }
double* lm_qvel(mjData* d) { return d->qvel; }
double* lm_qacc(mjData* d) { return d->qacc; }
double* lm_ctrl(mjData* d) { return d->ctrl; }
double* lm_xfrc_applied(mjData* d) { return d->xfrc_applied; }
double* lm_qfrc_bias(mjData* d) { return d->qfrc_bias; }
double* lm_qM(mjData* d) { return d->qM; }
double* lm_xpos(mjData* d) { return d->xpos; }
double* lm_xquat(mjData* d) { return d->xquat; }
double* lm_xmat(mjData* d) { return d->xmat; }
double* lm_xipos(mjData* d) { return d->xipos; }
double* lm_subtree_com(mjData* d) { return d->subtree_com; }
double* lm_site_xpos(mjData* d) { return d->site_xpos; }
double* lm_site_xmat(mjData* d) { return d->site_xmat; }
double* lm_geom_xpos(mjData* d) { return d->geom_xpos; }
double* lm_sensordata(mjData* d) { return d->sensordata; }

/* One contact of the current list: geoms, penetration distance, position and frame (normal first). */
void lm_contact(const mjData* d, int i, int* geom1, int* geom2, double* dist, double pos[3], double frame[9]) {
  const mjContact* c = d->contact + i;
  *geom1 = c->geom1;
  *geom2 = c->geom2;
  *dist = c->dist;
  memcpy(pos, c->pos, 3 * sizeof(double));
  memcpy(frame, c->frame, 9 * sizeof(double));
}
