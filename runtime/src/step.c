/* empc_step and the step state. Reads only what empc_init validated. */
#include "blob_read.h"
#include "empc/blob_format.h"

/* One corner of the grid cell: its node index and bilinear weight. */
typedef struct corner {
  uint32_t node;
  double w;
} corner;

/* Index of the cell containing v on a strictly increasing axis (clamped onto it) and the
 * position t in [0, 1] inside it. Returns 1 when v had to be clamped. */
static int locate_axis(const empc_ctrl* c, uint32_t axis, uint32_t n, double v, uint32_t* cell,
                       double* t) {
  const double lo = empc_scalar(c, axis), hi = empc_scalar(c, axis + n - 1);
  uint32_t i = 0;
  double a, b;
  int clamped = 0;
  if (v < lo) {
    v = lo;
    clamped = 1;
  } else if (v > hi) {
    v = hi;
    clamped = 1;
  }
  while (i + 2 < n && empc_scalar(c, axis + i + 1) <= v) ++i;
  a = empc_scalar(c, axis + i);
  b = empc_scalar(c, axis + i + 1);
  *cell = i;
  *t = (v - a) / (b - a);
  if (!(*t >= 0.0)) *t = 0.0; /* rounding, or an overflowing b - a: v is inside [a, b] */
  if (*t > 1.0) *t = 1.0;
  return clamped;
}

static double node_scalar(const empc_ctrl* c, uint32_t node, uint32_t field) {
  return empc_scalar(c, c->node_scalars + node * EMPC_NODE_SCALARS + field);
}

/* Where a controller's numbers and tree are, as local pointers: the hot loops then keep them in
 * registers instead of re-reading c's fields after every store (the uint32 counters could alias
 * them as far as the compiler knows). */
typedef struct view {
  const unsigned char* s; /* scalar section */
  const unsigned char* t; /* this controller's first tree node */
  int f32;
} view;

static inline double v_scalar(const view* v, uint32_t i) {
  return v->f32 ? empc_rd_f32(v->s + 4u * (size_t)i) : empc_rd_f64(v->s + 8u * (size_t)i);
}

static inline double v_dot(const view* v, uint32_t i, const double* x, const uint32_t n) {
  double acc = 0.0;
  uint32_t m;
  if (v->f32) {
    const unsigned char* p = v->s + 4u * (size_t)i;
    for (m = 0; m < n; ++m) acc += empc_rd_f32(p + 4u * m) * x[m];
  } else {
    const unsigned char* p = v->s + 8u * (size_t)i;
    for (m = 0; m < n; ++m) acc += empc_rd_f64(p + 8u * m) * x[m];
  }
  return acc;
}

/* Clamps theta onto the controller's box (returns 1 if it moved), descends its tree and
 * evaluates the leaf's law: out = K theta + k. Returns the levels descended in *levels. The
 * caller passes p as a constant (init proved the controller has it), so each of the two inlined
 * copies has fixed-length inner loops the compiler unrolls. */
static inline int eval_controller(const empc_ctrl* c, uint32_t ctrl, double* theta, double out[2],
                                  uint32_t* levels, const uint32_t p) {
  const uint32_t w = c->ctrl_words + ctrl * EMPC_CTRL_WORDS;
  const uint32_t node_first = empc_word(c, w + EMPC_C_NODE_FIRST);
  const uint32_t hp_first = empc_word(c, w + EMPC_C_HP_FIRST);
  const uint32_t depth = empc_word(c, w + EMPC_C_DEPTH);
  const uint32_t box = empc_word(c, w + EMPC_C_BOX);
  const uint32_t law_first = empc_word(c, w + EMPC_C_LAW_FIRST);
  view v;
  uint32_t m, lvl, node = 0, base, w0 = 0;
  int clamped = 0;
  v.s = c->blob + c->scalars_offset;
  v.t = c->blob + c->words_offset +
        4u * ((size_t)c->tree_words + (size_t)node_first * EMPC_TREE_WORDS);
  v.f32 = c->scalar_type == EMPC_SCALAR_FLOAT32;
  for (m = 0; m < p; ++m) {
    const double lb = v_scalar(&v, box + m), ub = v_scalar(&v, box + p + m);
    if (!(theta[m] >= lb)) { /* also catches NaN (from overflowing inputs): it becomes lb */
      theta[m] = lb;
      clamped = 1;
    } else if (theta[m] > ub) {
      theta[m] = ub;
      clamped = 1;
    }
  }
  /* init proved every path reaches a leaf within `depth` levels; the bound makes it explicit */
  for (lvl = 0; lvl <= depth; ++lvl) {
    const unsigned char* tn = v.t + 4u * EMPC_TREE_WORDS * (size_t)node;
    w0 = empc_rd_u32(tn);
    if (w0 & EMPC_TREE_LEAF) break;
    base = hp_first + w0 * (p + 1);
    node = empc_rd_u32(tn + 4) + (v_dot(&v, base, theta, p) > v_scalar(&v, base + p) ? 1u : 0u);
  }
  *levels = lvl;
  base = law_first + (w0 & ~EMPC_TREE_LEAF) * EMPC_NU * (p + 1);
  for (m = 0; m < EMPC_NU; ++m) {
    out[m] = v_dot(&v, base + m * p, theta, p) + v_scalar(&v, base + EMPC_NU * p + m);
  }
  return clamped;
}

static void hold_default(empc_ctrl* c) {
  c->u_prev[0] = node_scalar(c, 0, EMPC_NS_U_SS);
  c->u_prev[1] = node_scalar(c, 0, EMPC_NS_U_SS + 1);
}

void empc_reset(empc_ctrl* c) {
  if (c == NULL || c->ready != EMPC_READY) return;
  c->have_prev = 0;
  c->last_mode = -1;
  c->x_prev[0] = c->x_prev[1] = 0.0;
  c->u_ff_prev[0] = c->u_ff_prev[1] = 0.0;
  c->x_ff[0] = c->x_ff[1] = 0.0;
  hold_default(c);
}

void empc_reset_to(empc_ctrl* c, double u_egr, double u_vgt) {
  if (c == NULL || c->ready != EMPC_READY) return;
  empc_reset(c);
  if (empc_finite(u_egr) && empc_finite(u_vgt)) {
    c->u_prev[0] = u_egr;
    c->u_prev[1] = u_vgt;
  }
}

static int inputs_finite(const empc_inputs* in) {
  return empc_finite(in->p_im) && empc_finite(in->x_egr) && empc_finite(in->speed) &&
         empc_finite(in->fuel) && empc_finite(in->r_p_im) && empc_finite(in->r_x_egr);
}

/* Finds the cell's four corners and their weights out of rho; returns the flags it raised. */
static uint32_t find_corners(const empc_ctrl* c, const empc_inputs* in, corner k[4]) {
  uint32_t i, j, flags = 0;
  double ts, tf;
  if (locate_axis(c, c->speed_axis, c->n_speed, in->speed, &i, &ts)) flags |= EMPC_F_RHO_CLAMPED;
  if (locate_axis(c, c->fuel_axis, c->n_fuel, in->fuel, &j, &tf)) flags |= EMPC_F_RHO_CLAMPED;
  k[0].node = i * c->n_fuel + j;
  k[0].w = (1.0 - ts) * (1.0 - tf);
  k[1].node = (i + 1) * c->n_fuel + j;
  k[1].w = ts * (1.0 - tf);
  k[2].node = i * c->n_fuel + j + 1;
  k[2].w = (1.0 - ts) * tf;
  k[3].node = (i + 1) * c->n_fuel + j + 1;
  k[3].w = ts * tf;
  return flags;
}

empc_status empc_step(empc_ctrl* c, const empc_inputs* in, empc_outputs* out) {
  corner k[4];
  double x[2], r[2], u_ff[2] = {0.0, 0.0}, du0[2] = {0.0, 0.0}, ubar[2], u[2];
  double x_ss[2] = {0.0, 0.0}, u_ss[2] = {0.0, 0.0}, A[4] = {0, 0, 0, 0}, B[4] = {0, 0, 0, 0};
  uint32_t flags = 0, levels = 0, macs = 0, n, m, variant[4];
  if (c == NULL || in == NULL || out == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  if (in->mode != EMPC_MODE_FB && in->mode != EMPC_MODE_LUT_FF && in->mode != EMPC_MODE_MPC_FF) {
    return EMPC_E_MODE;
  }
  if (!inputs_finite(in)) {
    /* hold: the state is left as it was, so the next good step continues from here */
    out->u_egr = c->u_prev[0];
    out->u_vgt = c->u_prev[1];
    out->u_ff[0] = c->u_ff_prev[0];
    out->u_ff[1] = c->u_ff_prev[1];
    out->du0[0] = out->du0[1] = 0.0;
    out->flags = EMPC_F_BAD_INPUT;
    out->levels = 0;
    out->macs = 0;
    return EMPC_OK;
  }
  x[0] = in->p_im;
  x[1] = in->x_egr;
  r[0] = in->r_p_im;
  r[1] = in->r_x_egr;
  if (!c->have_prev) {
    flags |= EMPC_F_FIRST_STEP;
    c->x_prev[0] = x[0];
    c->x_prev[1] = x[1];
  }
  /* Entering FF MPC mode (or starting in it) starts the FF model at the measurement. */
  if (in->mode == EMPC_MODE_MPC_FF && (!c->have_prev || c->last_mode != EMPC_MODE_MPC_FF)) {
    c->x_ff[0] = x[0];
    c->x_ff[1] = x[1];
  }
  flags |= find_corners(c, in, k);

  /* Interpolated node data and the tuning variant of each corner (by the measured x_egr). */
  for (n = 0; n < 4; ++n) {
    const uint32_t node = k[n].node;
    const double w = k[n].w;
    variant[n] = x[1] >= node_scalar(c, node, EMPC_NS_X_EGR_SPLIT) ? 1u : 0u;
    if (w > 0.0) {
      if (variant[n]) flags |= EMPC_F_VARIANT1;
      if (!(empc_word(c, c->node_words + node * EMPC_NODE_WORDS + EMPC_NW_FLAGS) &
            EMPC_NODE_FEASIBLE)) {
        flags |= EMPC_F_INFEASIBLE_NODE;
      }
    }
    for (m = 0; m < 2; ++m) {
      x_ss[m] += w * node_scalar(c, node, EMPC_NS_X_SS + m);
      u_ss[m] += w * node_scalar(c, node, EMPC_NS_U_SS + m);
    }
    for (m = 0; m < 4; ++m) {
      A[m] += w * node_scalar(c, node, EMPC_NS_A + m);
      B[m] += w * node_scalar(c, node, EMPC_NS_B + m);
    }
  }

  /* Feedforward. */
  if (in->mode == EMPC_MODE_LUT_FF) {
    u_ff[0] = u_ss[0];
    u_ff[1] = u_ss[1];
  } else if (in->mode == EMPC_MODE_MPC_FF) {
    for (n = 0; n < 4; ++n) {
      const uint32_t node = k[n].node;
      const uint32_t ctrl =
          empc_word(c, c->node_words + node * EMPC_NODE_WORDS + EMPC_NW_FF + variant[n]);
      double theta[EMPC_P_FF], ut[2];
      for (m = 0; m < 2; ++m) {
        const double xs = node_scalar(c, node, EMPC_NS_X_SS + m);
        theta[m] = c->x_ff[m] - xs;
        theta[2 + m] = r[m] - xs;
      }
      uint32_t lv;
      if (eval_controller(c, ctrl, theta, ut, &lv, EMPC_P_FF)) flags |= EMPC_F_THETA_FF_CLAMPED;
      levels += lv;
      macs += (lv + EMPC_NU) * EMPC_P_FF;
      for (m = 0; m < 2; ++m) u_ff[m] += k[n].w * (node_scalar(c, node, EMPC_NS_U_SS + m) + ut[m]);
    }
  }
  /* A changed mode (or the first step) takes the new feedforward as its own previous value, so
   * switching does not kick the command. */
  for (m = 0; m < 2; ++m) {
    const double ff_prev = (!c->have_prev || c->last_mode != in->mode) ? u_ff[m] : c->u_ff_prev[m];
    ubar[m] = c->u_prev[m] + u_ff[m] - ff_prev;
  }

  /* Feedback: theta_fb = [dx, e, x_prev, ubar_prev], the same for every corner. */
  for (n = 0; n < 4; ++n) {
    const uint32_t node = k[n].node;
    const uint32_t ctrl =
        empc_word(c, c->node_words + node * EMPC_NODE_WORDS + EMPC_NW_FB + variant[n]);
    double theta[EMPC_P_FB], d[2];
    for (m = 0; m < 2; ++m) {
      theta[m] = x[m] - c->x_prev[m];
      theta[2 + m] = x[m] - r[m];
      theta[4 + m] = c->x_prev[m];
      theta[6 + m] = ubar[m];
    }
    uint32_t lv;
    if (eval_controller(c, ctrl, theta, d, &lv, EMPC_P_FB)) flags |= EMPC_F_THETA_FB_CLAMPED;
    levels += lv;
    macs += (lv + EMPC_NU) * EMPC_P_FB;
    du0[0] += k[n].w * d[0];
    du0[1] += k[n].w * d[1];
  }

  for (m = 0; m < 2; ++m) {
    const double lo = empc_scalar(c, c->limits + m), hi = empc_scalar(c, c->limits + 2 + m);
    u[m] = ubar[m] + du0[m];
    if (u[m] < lo) {
      u[m] = lo;
      flags |= EMPC_F_U_CLAMPED;
    } else if (u[m] > hi) {
      u[m] = hi;
      flags |= EMPC_F_U_CLAMPED;
    }
  }

  /* Numbers of a valid blob can still overflow (huge coefficients times huge theta): never let
   * a non-finite value out or into the state; hold the last command instead. */
  if (!empc_finite(u[0]) || !empc_finite(u[1]) || !empc_finite(u_ff[0]) || !empc_finite(u_ff[1]) ||
      !empc_finite(ubar[0]) || !empc_finite(ubar[1])) {
    out->u_egr = c->u_prev[0];
    out->u_vgt = c->u_prev[1];
    out->u_ff[0] = c->u_ff_prev[0];
    out->u_ff[1] = c->u_ff_prev[1];
    out->du0[0] = out->du0[1] = 0.0;
    out->flags = flags | EMPC_F_NUMERIC;
    out->levels = levels;
    out->macs = macs;
    return EMPC_OK;
  }

  /* FF model, with the bilinearly interpolated LPV model and steady state:
   * x_ff(k+1) = x_ss + A (x_ff - x_ss) + B (u_ff - u_ss). */
  if (in->mode == EMPC_MODE_MPC_FF) {
    const double xt0 = c->x_ff[0] - x_ss[0], xt1 = c->x_ff[1] - x_ss[1];
    const double ut0 = u_ff[0] - u_ss[0], ut1 = u_ff[1] - u_ss[1];
    c->x_ff[0] = x_ss[0] + A[0] * xt0 + A[1] * xt1 + B[0] * ut0 + B[1] * ut1;
    c->x_ff[1] = x_ss[1] + A[2] * xt0 + A[3] * xt1 + B[2] * ut0 + B[3] * ut1;
    if (!empc_finite(c->x_ff[0]) || !empc_finite(c->x_ff[1])) {
      c->x_ff[0] = x[0]; /* the model diverged: restart it at the measurement */
      c->x_ff[1] = x[1];
      flags |= EMPC_F_NUMERIC;
    }
  }

  c->x_prev[0] = x[0];
  c->x_prev[1] = x[1];
  c->u_prev[0] = u[0];
  c->u_prev[1] = u[1];
  c->u_ff_prev[0] = u_ff[0];
  c->u_ff_prev[1] = u_ff[1];
  c->have_prev = 1;
  c->last_mode = in->mode;

  out->u_egr = u[0];
  out->u_vgt = u[1];
  out->u_ff[0] = u_ff[0];
  out->u_ff[1] = u_ff[1];
  out->du0[0] = du0[0];
  out->du0[1] = du0[1];
  out->flags = flags;
  out->levels = levels;
  out->macs = macs;
  return EMPC_OK;
}

empc_status empc_steady_state(const empc_ctrl* c, double speed, double fuel, double x_ss[2],
                              double u_ss[2]) {
  empc_inputs in;
  corner k[4];
  uint32_t n, m;
  if (c == NULL || x_ss == NULL || u_ss == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  in.speed = empc_finite(speed) ? speed : 0.0;
  in.fuel = empc_finite(fuel) ? fuel : 0.0;
  find_corners(c, &in, k);
  for (m = 0; m < 2; ++m) {
    x_ss[m] = u_ss[m] = 0.0;
    for (n = 0; n < 4; ++n) {
      x_ss[m] += k[n].w * node_scalar(c, k[n].node, EMPC_NS_X_SS + m);
      u_ss[m] += k[n].w * node_scalar(c, k[n].node, EMPC_NS_U_SS + m);
    }
  }
  return EMPC_OK;
}

empc_status empc_eval_node(const empc_ctrl* c, uint32_t node, uint32_t kind, uint32_t variant,
                           const double* theta, double move[2], int* clamped) {
  double t[EMPC_P_FB];
  uint32_t m, ctrl, levels;
  const uint32_t p = kind == 0u ? EMPC_P_FB : EMPC_P_FF;
  int moved;
  if (c == NULL || theta == NULL || move == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  if (node >= c->n_speed * c->n_fuel || kind > 1u || variant > 1u) return EMPC_E_INDEX;
  for (m = 0; m < p; ++m) {
    if (!empc_finite(theta[m])) return EMPC_E_VALUE;
    t[m] = theta[m];
  }
  ctrl = empc_word(
      c, c->node_words + node * EMPC_NODE_WORDS + (kind == 0u ? EMPC_NW_FB : EMPC_NW_FF) + variant);
  moved = kind == 0u ? eval_controller(c, ctrl, t, move, &levels, EMPC_P_FB)
                     : eval_controller(c, ctrl, t, move, &levels, EMPC_P_FF);
  if (clamped != NULL) *clamped = moved;
  return EMPC_OK;
}

empc_status empc_get_state(const empc_ctrl* c, empc_state* state) {
  uint32_t m;
  if (c == NULL || state == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  state->have_prev = c->have_prev;
  state->last_mode = c->last_mode;
  for (m = 0; m < 2; ++m) {
    state->x_prev[m] = c->x_prev[m];
    state->u_prev[m] = c->u_prev[m];
    state->u_ff_prev[m] = c->u_ff_prev[m];
    state->x_ff[m] = c->x_ff[m];
  }
  return EMPC_OK;
}

const char* empc_status_name(empc_status s) {
  switch (s) {
    case EMPC_OK:
      return "ok";
    case EMPC_E_NULL:
      return "null argument";
    case EMPC_E_TRUNCATED:
      return "truncated blob";
    case EMPC_E_MAGIC:
      return "bad magic";
    case EMPC_E_VERSION:
      return "unsupported version";
    case EMPC_E_CRC:
      return "CRC mismatch";
    case EMPC_E_HEADER:
      return "bad header";
    case EMPC_E_RANGE:
      return "table out of range";
    case EMPC_E_INDEX:
      return "index out of range";
    case EMPC_E_TREE:
      return "malformed tree";
    case EMPC_E_VALUE:
      return "bad value";
    case EMPC_E_NOT_INIT:
      return "not initialised";
    case EMPC_E_MODE:
      return "bad mode";
  }
  return "unknown status";
}
