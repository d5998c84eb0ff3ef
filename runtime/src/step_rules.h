#ifndef EMPC_STEP_RULES_H
#define EMPC_STEP_RULES_H
/* The step's rules, once: the cell of rho and its four corners, the tuning variant, theta formed
 * and clamped, the combination of feedforward and feedback, the command's limits, the hold on a
 * non-finite value, the FF model and the state. Private to the runtime; empc_step (on the ECU)
 * and empc_step_with (off it) are the two ways in, and they differ only in where a corner's
 * first move comes from: corner_moves. */
#include "descent.h"

/* One corner of the grid cell: its node index and bilinear weight. */
typedef struct corner {
  uint32_t node;
  double w;
} corner;

/* A law from outside (empc_step_with), or none: on the ECU `fn` is a constant NULL after
 * inlining, so its test costs nothing there. */
typedef struct outside_law {
  empc_corner_law fn;
  void* ctx;
} outside_law;

/* What the step's phases hand on to each other. */
typedef struct step_work {
  corner k[4];         /* the cell's corners */
  uint32_t variant[4]; /* each corner's tuning variant, by the measured x_egr */
  ctrl_view fb[4];     /* the corners' FB controllers */
  double x[2], r[2];   /* measurement, set-point */
  double x_prev[2];    /* the previous measurement (x on the first step) */
  double x_ff[2];      /* the FF model's state (x on entering FF MPC mode) */
  /* The bilinearly interpolated node fields x_ss[2], u_ss[2], A[4], B[4] (their blob order);
   * only those the mode uses. */
  double lpv[12];
  double u_ff[2], ubar[2], du0[2], u[2];
  uint32_t flags, levels, macs, laws;
} step_work;

/* Index of the cell containing v on a strictly increasing axis of n >= 2 points (clamped onto
 * it) and the position t in [0, 1] inside it, by bisection. Returns 1 when v had to be clamped. */
EMPC_HOT int locate_axis(const unsigned char* s, uint32_t axis, uint32_t n, double v,
                         uint32_t* cell, double* t, const int f32) {
  const double lo = rd_scalar(s, axis, f32), hi = rd_scalar(s, axis + n - 1, f32);
  uint32_t a = 0, b = n - 1; /* invariant: axis[a] <= v, and v < axis[b] or b = n - 1 */
  double xa, xb;
  int clamped = 0;
  if (v < lo) {
    v = lo;
    clamped = 1;
  } else if (v > hi) {
    v = hi;
    clamped = 1;
  }
  while (b - a > 1) {
    const uint32_t mid = (a + b) / 2;
    if (rd_scalar(s, axis + mid, f32) <= v) {
      a = mid;
    } else {
      b = mid;
    }
  }
  xa = rd_scalar(s, axis + a, f32);
  xb = rd_scalar(s, axis + a + 1, f32);
  *cell = a;
  *t = (v - xa) / (xb - xa);
  if (!(*t >= 0.0)) *t = 0.0; /* rounding, or an overflowing b - a: v is inside [a, b] */
  if (*t > 1.0) *t = 1.0;
  return clamped;
}

/* Finds the cell's four corners and their weights out of rho; returns the flags it raised. */
EMPC_HOT uint32_t find_corners(const empc_ctrl* c, double speed, double fuel, corner k[4],
                               const int f32) {
  const unsigned char* const s = c->blob + c->scalars_offset;
  uint32_t i, j, flags = 0;
  double ts, tf;
  if (locate_axis(s, c->speed_axis, c->n_speed, speed, &i, &ts, f32)) flags |= EMPC_F_RHO_CLAMPED;
  if (locate_axis(s, c->fuel_axis, c->n_fuel, fuel, &j, &tf, f32)) flags |= EMPC_F_RHO_CLAMPED;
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

static inline int inputs_finite(const empc_inputs* in) {
  return empc_finite(in->p_im) && empc_finite(in->x_egr) && empc_finite(in->speed) &&
         empc_finite(in->fuel) && empc_finite(in->r_p_im) && empc_finite(in->r_x_egr);
}

/* The held command: the last one, with its feedforward; no move. */
EMPC_HOT void hold(const empc_ctrl* c, empc_outputs* out, uint32_t flags, uint32_t levels,
                   uint32_t macs, uint32_t laws) {
  out->u_egr = c->u_prev[0];
  out->u_vgt = c->u_prev[1];
  out->u_ff[0] = c->u_ff_prev[0];
  out->u_ff[1] = c->u_ff_prev[1];
  out->du0[0] = out->du0[1] = 0.0;
  out->flags = flags;
  out->levels = levels;
  out->macs = macs;
  out->laws = laws;
}

/* The measurement, the set-point and the state the step starts from. The state itself is written
 * only once the step has its command (commit), so a failed or held step leaves it as it was. */
EMPC_HOT void start_step(const empc_ctrl* c, const empc_inputs* in, step_work* s) {
  /* Entering FF MPC mode (or starting in it) starts the FF model at the measurement. */
  const int enter_ff =
      in->mode == EMPC_MODE_MPC_FF && (!c->have_prev || c->last_mode != EMPC_MODE_MPC_FF);
  uint32_t m;
  s->x[0] = in->p_im;
  s->x[1] = in->x_egr;
  s->r[0] = in->r_p_im;
  s->r[1] = in->r_x_egr;
  s->flags = c->have_prev ? 0u : EMPC_F_FIRST_STEP;
  s->levels = s->macs = s->laws = 0;
  for (m = 0; m < 2; ++m) {
    s->x_prev[m] = c->have_prev ? c->x_prev[m] : s->x[m]; /* the first step has dx = 0 */
    s->x_ff[m] = enter_ff ? s->x[m] : c->x_ff[m];
    s->u_ff[m] = s->du0[m] = 0.0;
  }
  for (m = 0; m < 12; ++m) s->lpv[m] = 0.0;
}

/* The cell's corners out of rho, each corner's tuning variant (by the measured x_egr), and the
 * node fields the mode uses blended: u_ss for the LUT feedforward, all of them for the FF model. */
EMPC_HOT void cell_data(const empc_ctrl* c, const empc_inputs* in, step_work* s, const int f32) {
  uint32_t n;
  s->flags |= find_corners(c, in->speed, in->fuel, s->k, f32);
  for (n = 0; n < 4; ++n) {
    const uint32_t node = s->k[n].node;
    const double w = s->k[n].w;
    s->variant[n] = s->x[1] >= node_field(c, node, EMPC_NS_X_EGR_SPLIT, f32) ? 1u : 0u;
    if (w > 0.0) {
      if (s->variant[n]) s->flags |= EMPC_F_VARIANT1;
      if (!(empc_word(c, c->node_words + node * EMPC_NODE_WORDS + EMPC_NW_FLAGS) &
            EMPC_NODE_FEASIBLE)) {
        s->flags |= EMPC_F_INFEASIBLE_NODE;
      }
    }
    if (in->mode == EMPC_MODE_MPC_FF) {
      blend_fields(c, node, EMPC_NS_X_SS, 12u, w, s->lpv, f32);
    } else if (in->mode == EMPC_MODE_LUT_FF) {
      blend_fields(c, node, EMPC_NS_U_SS, 2u, w, s->lpv + EMPC_NS_U_SS, f32);
    }
  }
}

/* The corners' controllers of one kind (0 FB, 1 FF), each in its variant. */
EMPC_HOT void view_corners(const empc_ctrl* c, const step_work* s, const uint32_t kind,
                           ctrl_view v[4], const int f32) {
  const uint32_t slot = kind == 0u ? EMPC_NW_FB : EMPC_NW_FF;
  uint32_t n;
  for (n = 0; n < 4; ++n) {
    v[n] = view_controller(
        c, empc_word(c, c->node_words + s->k[n].node * EMPC_NODE_WORDS + slot + s->variant[n]),
        f32);
  }
}

/* Each corner's theta clamped onto its controller's box; returns 1 if some theta moved. */
EMPC_HOT int clamp_corners(const ctrl_view v[4], double theta[4][EMPC_P_MAX], const uint32_t p,
                           const int f32) {
  uint32_t n;
  int clamped = 0;
  for (n = 0; n < 4; ++n) clamped |= clamp_theta(theta[n], v[n].box, p, f32);
  return clamped;
}

/* The first moves of the four corners' controllers of one kind at their clamped theta, the
 * levels each took and (in *laws) the laws the four evaluated: the one place a corner's law comes
 * from. On the ECU (no outside law) the blob's point location; off it the caller's law, asked
 * about the four corners at once (one law per corner). Returns 1 when the caller's law failed,
 * else 0. */
EMPC_HOT int corner_moves(const ctrl_view v[4], const step_work* s, const uint32_t kind,
                          double theta[4][EMPC_P_MAX], double move[4][2], uint32_t levels[4],
                          uint32_t* laws, const uint32_t p, const int f32, const outside_law* law) {
  empc_corner q[4];
  uint32_t n;
  if (law->fn == NULL) {
    *laws = blob_moves(v, theta, move, levels, p, f32);
    return 0;
  }
  *laws = 4u;
  for (n = 0; n < 4; ++n) {
    q[n].node = s->k[n].node;
    q[n].variant = s->variant[n];
    q[n].weight = s->k[n].w;
    q[n].theta = theta[n];
    move[n][0] = move[n][1] = 0.0;
    levels[n] = 0;
  }
  return law->fn(law->ctx, kind, q, move, levels) != 0;
}

/* The feedforward: u_ss(rho) for the LUT; for the FF MPC each corner's u_ss + ut_0 of its FF
 * controller at theta_ff = [x_ff - x_ss, r - x_ss] (that corner's x_ss), blended. Returns 1 when
 * an outside law failed. */
EMPC_HOT int feedforward(const empc_ctrl* c, const int mode, step_work* s, const int f32,
                         const outside_law* law) {
  ctrl_view ff[4];
  uint32_t lv[4], laws, n, m;
  double theta[4][EMPC_P_MAX], ut[4][2];
  if (mode == EMPC_MODE_LUT_FF) {
    s->u_ff[0] = s->lpv[EMPC_NS_U_SS];
    s->u_ff[1] = s->lpv[EMPC_NS_U_SS + 1];
    return 0;
  }
  if (mode != EMPC_MODE_MPC_FF) return 0;
  view_corners(c, s, 1u, ff, f32);
  for (n = 0; n < 4; ++n) {
    for (m = 0; m < 2; ++m) {
      const double xs = node_field(c, s->k[n].node, EMPC_NS_X_SS + m, f32);
      theta[n][m] = s->x_ff[m] - xs;
      theta[n][2 + m] = s->r[m] - xs;
    }
  }
  if (clamp_corners(ff, theta, EMPC_P_FF, f32)) s->flags |= EMPC_F_THETA_FF_CLAMPED;
  if (corner_moves(ff, s, 1u, theta, ut, lv, &laws, EMPC_P_FF, f32, law)) return 1;
  s->laws += laws;
  s->macs += EMPC_NU * laws * EMPC_P_FF;
  for (n = 0; n < 4; ++n) {
    s->levels += lv[n];
    s->macs += lv[n] * EMPC_P_FF;
    for (m = 0; m < 2; ++m) {
      s->u_ff[m] += s->k[n].w * (node_field(c, s->k[n].node, EMPC_NS_U_SS + m, f32) + ut[n][m]);
    }
  }
  return 0;
}

/* ubar_(k-1) = u_(k-1) + u_ff,k - u_ff,(k-1). A changed mode (or the first step) takes the new
 * feedforward as its own previous value, so switching does not kick the command. */
EMPC_HOT void combine(const empc_ctrl* c, const int mode, step_work* s) {
  uint32_t m;
  for (m = 0; m < 2; ++m) {
    const double ff_prev = (!c->have_prev || c->last_mode != mode) ? s->u_ff[m] : c->u_ff_prev[m];
    s->ubar[m] = c->u_prev[m] + s->u_ff[m] - ff_prev;
  }
}

/* The feedback: du_0 blended over the corners' FB controllers at theta_fb = [dx, e, x_prev,
 * ubar_prev], the same for every corner before clamping. Returns 1 when an outside law failed. */
EMPC_HOT int feedback(step_work* s, const int f32, const outside_law* law) {
  uint32_t lv[4], laws, n, m;
  double theta[4][EMPC_P_MAX], d[4][2];
  for (n = 0; n < 4; ++n) {
    for (m = 0; m < 2; ++m) {
      theta[n][m] = s->x[m] - s->x_prev[m];
      theta[n][2 + m] = s->x[m] - s->r[m];
      theta[n][4 + m] = s->x_prev[m];
      theta[n][6 + m] = s->ubar[m];
    }
  }
  if (clamp_corners(s->fb, theta, EMPC_P_FB, f32)) s->flags |= EMPC_F_THETA_FB_CLAMPED;
  if (corner_moves(s->fb, s, 0u, theta, d, lv, &laws, EMPC_P_FB, f32, law)) return 1;
  s->laws += laws;
  s->macs += EMPC_NU * laws * EMPC_P_FB;
  for (n = 0; n < 4; ++n) {
    s->levels += lv[n];
    s->macs += lv[n] * EMPC_P_FB;
    s->du0[0] += s->k[n].w * d[n][0];
    s->du0[1] += s->k[n].w * d[n][1];
  }
  return 0;
}

/* u_k = ubar_(k-1) + du_0, clamped onto [u_min, u_max]. */
EMPC_HOT void command(const empc_ctrl* c, step_work* s, const int f32) {
  uint32_t m;
  for (m = 0; m < 2; ++m) {
    const double lo = rd_scalar(c->blob + c->scalars_offset, c->limits + m, f32);
    const double hi = rd_scalar(c->blob + c->scalars_offset, c->limits + 2 + m, f32);
    s->u[m] = s->ubar[m] + s->du0[m];
    if (s->u[m] < lo) {
      s->u[m] = lo;
      s->flags |= EMPC_F_U_CLAMPED;
    } else if (s->u[m] > hi) {
      s->u[m] = hi;
      s->flags |= EMPC_F_U_CLAMPED;
    }
  }
}

EMPC_HOT int results_finite(const step_work* s) {
  return empc_finite(s->u[0]) && empc_finite(s->u[1]) && empc_finite(s->u_ff[0]) &&
         empc_finite(s->u_ff[1]) && empc_finite(s->ubar[0]) && empc_finite(s->ubar[1]);
}

/* The FF model one step on, with the bilinearly interpolated LPV model and steady state:
 * x_ff(k+1) = x_ss + A (x_ff - x_ss) + B (u_ff - u_ss). A diverged model restarts at the
 * measurement. */
EMPC_HOT void advance_ff_model(step_work* s) {
  const double* const x_ss = s->lpv + EMPC_NS_X_SS;
  const double* const u_ss = s->lpv + EMPC_NS_U_SS;
  const double* const A = s->lpv + EMPC_NS_A;
  const double* const B = s->lpv + EMPC_NS_B;
  const double xt0 = s->x_ff[0] - x_ss[0], xt1 = s->x_ff[1] - x_ss[1];
  const double ut0 = s->u_ff[0] - u_ss[0], ut1 = s->u_ff[1] - u_ss[1];
  s->x_ff[0] = x_ss[0] + A[0] * xt0 + A[1] * xt1 + B[0] * ut0 + B[1] * ut1;
  s->x_ff[1] = x_ss[1] + A[2] * xt0 + A[3] * xt1 + B[2] * ut0 + B[3] * ut1;
  if (!empc_finite(s->x_ff[0]) || !empc_finite(s->x_ff[1])) {
    s->x_ff[0] = s->x[0];
    s->x_ff[1] = s->x[1];
    s->flags |= EMPC_F_NUMERIC;
  }
}

/* The step's results into the state and the outputs. */
EMPC_HOT void commit(empc_ctrl* c, const int mode, const step_work* s, empc_outputs* out) {
  uint32_t m;
  for (m = 0; m < 2; ++m) {
    if (mode == EMPC_MODE_MPC_FF) c->x_ff[m] = s->x_ff[m];
    c->x_prev[m] = s->x[m];
    c->u_prev[m] = s->u[m];
    c->u_ff_prev[m] = s->u_ff[m];
    out->u_ff[m] = s->u_ff[m];
    out->du0[m] = s->du0[m];
  }
  c->have_prev = 1;
  c->last_mode = mode;
  out->u_egr = s->u[0];
  out->u_vgt = s->u[1];
  out->flags = s->flags;
  out->levels = s->levels;
  out->macs = s->macs;
  out->laws = s->laws;
}

/* One step. `law` NULL-fn: the blob's point location (empc_step); otherwise the caller's. */
EMPC_HOT empc_status step_typed(empc_ctrl* c, const empc_inputs* in, empc_outputs* out,
                                const int f32, const outside_law* law) {
  step_work s;
  uint32_t n;
  if (in->mode != EMPC_MODE_FB && in->mode != EMPC_MODE_LUT_FF && in->mode != EMPC_MODE_MPC_FF) {
    return EMPC_E_MODE;
  }
  if (!inputs_finite(in)) {
    hold(c, out, EMPC_F_BAD_INPUT, 0u, 0u, 0u); /* the state stays, so the next good step goes on */
    return EMPC_OK;
  }
  start_step(c, in, &s);
  cell_data(c, in, &s, f32);
  /* The feedback's controllers, and their first reads requested (see prefetch_start). */
  view_corners(c, &s, 0u, s.fb, f32);
  for (n = 0; n < 4; ++n) prefetch_start(&s.fb[n], EMPC_P_FB, f32);
  if (feedforward(c, in->mode, &s, f32, law)) return EMPC_E_LAW;
  combine(c, in->mode, &s);
  if (feedback(&s, f32, law)) return EMPC_E_LAW;
  command(c, &s, f32);
  /* Numbers of a valid blob can still overflow (huge coefficients times huge theta): never let
   * a non-finite value out or into the state; hold the last command instead. */
  if (!results_finite(&s)) {
    hold(c, out, s.flags | EMPC_F_NUMERIC, s.levels, s.macs, s.laws);
    return EMPC_OK;
  }
  if (in->mode == EMPC_MODE_MPC_FF) advance_ff_model(&s);
  commit(c, in->mode, &s, out);
  return EMPC_OK;
}

#endif /* EMPC_STEP_RULES_H */
