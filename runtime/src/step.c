/* empc_step and the step state: the ECU's way into the step's rules (step_rules.h), with the
 * blob's point location for every corner. Reads only what empc_init validated. */
#include "step_rules.h"

static void hold_default(empc_ctrl* c) {
  c->u_prev[0] = empc_scalar(c, c->node_scalars + EMPC_NS_U_SS);
  c->u_prev[1] = empc_scalar(c, c->node_scalars + EMPC_NS_U_SS + 1);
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

empc_status empc_step(empc_ctrl* c, const empc_inputs* in, empc_outputs* out) {
  /* no outside law: after inlining, corner_moves is the blob's descent and nothing else */
  const outside_law none = {NULL, NULL};
  if (c == NULL || in == NULL || out == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  return c->scalar_type == EMPC_SCALAR_FLOAT32 ? step_typed(c, in, out, 1, &none)
                                               : step_typed(c, in, out, 0, &none);
}

empc_status empc_steady_state(const empc_ctrl* c, double speed, double fuel, double x_ss[2],
                              double u_ss[2]) {
  corner k[4];
  uint32_t n, m;
  if (c == NULL || x_ss == NULL || u_ss == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  speed = empc_finite(speed) ? speed : 0.0;
  fuel = empc_finite(fuel) ? fuel : 0.0;
  if (c->scalar_type == EMPC_SCALAR_FLOAT32) {
    find_corners(c, speed, fuel, k, 1);
  } else {
    find_corners(c, speed, fuel, k, 0);
  }
  for (m = 0; m < 2; ++m) {
    x_ss[m] = u_ss[m] = 0.0;
    for (n = 0; n < 4; ++n) {
      x_ss[m] += k[n].w *
                 empc_scalar(c, c->node_scalars + k[n].node * EMPC_NODE_SCALARS + EMPC_NS_X_SS + m);
      u_ss[m] += k[n].w *
                 empc_scalar(c, c->node_scalars + k[n].node * EMPC_NODE_SCALARS + EMPC_NS_U_SS + m);
    }
  }
  return EMPC_OK;
}

empc_status empc_eval_node(const empc_ctrl* c, uint32_t node, uint32_t kind, uint32_t variant,
                           const double* theta, double move[2], int* clamped) {
  double t[EMPC_P_FB];
  uint32_t m, ctrl, levels, laws;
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
  if (c->scalar_type == EMPC_SCALAR_FLOAT32) {
    moved = kind == 0u ? eval_controller(c, ctrl, t, move, &levels, &laws, EMPC_P_FB, 1)
                       : eval_controller(c, ctrl, t, move, &levels, &laws, EMPC_P_FF, 1);
  } else {
    moved = kind == 0u ? eval_controller(c, ctrl, t, move, &levels, &laws, EMPC_P_FB, 0)
                       : eval_controller(c, ctrl, t, move, &levels, &laws, EMPC_P_FF, 0);
  }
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
    case EMPC_E_LAW:
      return "the outside law failed";
    case EMPC_E_LATTICE:
      return "malformed lattice leaf";
  }
  return "unknown status";
}
