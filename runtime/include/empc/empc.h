#ifndef EMPC_EMPC_H
#define EMPC_EMPC_H
/* The ECU runtime of empc: validates a controller blob once, then each 20 ms step locates theta
 * in the four corner controllers of the operating point's grid cell, evaluates their first-move
 * laws, blends them bilinearly and combines feedforward and feedback as the paper does:
 *   ubar_(k-1) = u_(k-1) + u_ff,k - u_ff,(k-1),   u_k = clamp(ubar_(k-1) + du_0, u_min, u_max).
 * No heap, no global state, no libm beyond fabs and sqrt: all memory is the caller's empc_ctrl
 * (fixed size) and the blob, which is read in place (any alignment) and must stay valid while it
 * is used.
 * Units are the model's (docs/conventions.md): p_im in bar, x_egr a fraction, u in percent. */
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum empc_status {
  EMPC_OK = 0,
  EMPC_E_NULL = 1,      /* a NULL argument */
  EMPC_E_TRUNCATED = 2, /* the buffer is shorter than the header or than total_size */
  EMPC_E_MAGIC = 3,     /* not an empc blob */
  EMPC_E_VERSION = 4,   /* a blob version this runtime does not read */
  EMPC_E_CRC = 5,       /* the CRC-32 does not match: corrupted */
  EMPC_E_HEADER = 6,    /* header values wrong: scalar type, dimensions, counts, reserved */
  EMPC_E_RANGE = 7,     /* a section or table lies outside the blob */
  EMPC_E_INDEX = 8,     /* an index (controller, hyperplane, law) out of its range */
  EMPC_E_TREE = 9,      /* a tree is not a full breadth-first tree or is too deep */
  EMPC_E_VALUE = 10,    /* a non-finite number, axes not increasing, u_min > u_max, lb > ub */
  EMPC_E_NOT_INIT = 11, /* empc_step on a controller that empc_init did not accept */
  EMPC_E_MODE = 12,     /* an unknown mode */
  EMPC_E_LAW = 13,      /* empc_step_with: the caller's corner law reported a failure */
  EMPC_E_LATTICE = 14   /* a lattice record malformed: its counts, masks or unused bits, a record
                           no leaf names, or the header's most laws and terms not those of the
                           records */
} empc_status;

typedef enum empc_mode {
  EMPC_MODE_FB = 0,     /* feedback MPC only (u_ff = 0) */
  EMPC_MODE_LUT_FF = 1, /* steady-state look-up feedforward u_ff = u_ss(rho), plus feedback */
  EMPC_MODE_MPC_FF = 2  /* feedforward MPC on its own model state, plus feedback */
} empc_mode;

/* Status flags of a step (empc_outputs.flags): what the step had to do, never silently. */
#define EMPC_F_BAD_INPUT 0x01u        /* a NaN or infinite input: the last command is held */
#define EMPC_F_RHO_CLAMPED 0x02u      /* speed or fuel outside the grid: clamped onto it */
#define EMPC_F_THETA_FB_CLAMPED 0x04u /* theta_fb outside some corner's box: clamped onto it */
#define EMPC_F_THETA_FF_CLAMPED 0x08u /* theta_ff outside some corner's box: clamped onto it */
#define EMPC_F_U_CLAMPED 0x10u        /* the command hit u_min or u_max */
#define EMPC_F_INFEASIBLE_NODE 0x20u  /* a corner with weight > 0 lies above the full-load curve */
#define EMPC_F_VARIANT1 0x40u         /* some corner used its second tuning variant */
#define EMPC_F_FIRST_STEP 0x80u       /* no previous step: dx = 0 and the FF state starts at x */
#define EMPC_F_NUMERIC                                               \
  0x100u /* an overflow to inf/NaN inside the step: the last command \
            is held (or the FF model restarted at x) */

typedef struct empc_inputs {
  double p_im;    /* measured intake manifold pressure [bar] */
  double x_egr;   /* measured EGR fraction [-] */
  double speed;   /* engine speed [rpm] */
  double fuel;    /* injected fuel [mg/cycle/cylinder] */
  double r_p_im;  /* set-point of p_im [bar] */
  double r_x_egr; /* set-point of x_egr [-] */
  int mode;       /* an empc_mode */
} empc_inputs;

typedef struct empc_outputs {
  double u_egr, u_vgt; /* the commands [%] */
  double u_ff[2];      /* the feedforward term of this step (0 in FB mode) */
  double du0[2];       /* the blended feedback move */
  uint32_t flags;      /* EMPC_F_* */
  uint32_t levels;     /* tree levels descended in this step, all corners and trees */
  uint32_t macs;       /* multiply-adds in the descents and the laws of this step */
  uint32_t laws;       /* laws evaluated: one per corner and tree, a lattice leaf's n */
} empc_outputs;

/* The controller: fixed size, owned by the caller. Its fields are the runtime's; read them only
 * through the functions below. */
typedef struct empc_ctrl {
  const unsigned char* blob;
  uint32_t total_size, scalar_type, scalar_size;
  uint32_t n_speed, n_fuel, n_ctrl, n_tree_nodes, max_depth;
  uint32_t scalars_offset, words_offset, n_scalars, n_words;
  uint32_t speed_axis, fuel_axis, limits, node_scalars, node_words, ctrl_words, tree_words;
  uint32_t n_lat_words, lat_words, max_lat_laws, max_lat_terms, lat_starts;
  uint32_t ready; /* EMPC_READY after a successful empc_init */
  /* step state */
  int have_prev, last_mode;
  double x_prev[2], u_prev[2], u_ff_prev[2], x_ff[2];
} empc_ctrl;

/* Validates the blob completely (magic, version, CRC-32, every count, offset, index and number,
 * the shape and depth of every tree) and prepares `c`. Nothing is read from the blob outside what
 * was validated here, so empc_step cannot loop or read out of bounds. On failure `c` is left
 * unusable (empc_step returns EMPC_E_NOT_INIT). */
empc_status empc_init(empc_ctrl* c, const void* blob, size_t len);

/* Forgets the step state. The next step starts from dx = 0, the FF model at the measured x and
 * the held command at u_ss of grid node (0, 0) (idle) until a step succeeds. */
void empc_reset(empc_ctrl* c);

/* As empc_reset, but the previous command (for the rate-based combination and for holding) is
 * the actuators' present position: a bumpless start. */
void empc_reset_to(empc_ctrl* c, double u_egr, double u_vgt);

/* One control step. Returns EMPC_OK whenever `out` holds a command (check out->flags), or an
 * error with `out` untouched. */
empc_status empc_step(empc_ctrl* c, const empc_inputs* in, empc_outputs* out);

/* Facts about an initialised controller, for tools and benchmarks. */
typedef struct empc_info {
  /* n_tree_nodes counts the trees' splits (nodes with a hyperplane), as the blob stores them */
  uint32_t scalar_type, n_speed, n_fuel, n_ctrl, n_tree_nodes, max_depth, total_size;
  /* the most laws of one lattice leaf and the most masks of one of its outputs (0 without
   * lattice leaves): with max_depth, a step's static worst case (docs/blob.md) */
  uint32_t max_lattice_laws, max_lattice_terms;
  double speed_min, speed_max, fuel_min, fuel_max; /* the grid's extent */
} empc_info;
empc_status empc_get_info(const empc_ctrl* c, empc_info* info);

/* The steady state x_ss(rho), u_ss(rho) interpolated as a step does it (rho clamped onto the
 * grid): the set-point map of the compiled grid. */
empc_status empc_steady_state(const empc_ctrl* c, double speed, double fuel, double x_ss[2],
                              double u_ss[2]);

/* One grid node's own controller, without the step's blending: the first move (du_0 for
 * kind 0 = FB with p = 8, ut_0 for kind 1 = FF with p = 4) of `variant` (0 or 1; a node with one
 * variant stores it twice) at theta, clamped onto the controller's box first (*clamped says so;
 * NULL allowed). For verification against the online QP: it runs the code empc_step runs. */
empc_status empc_eval_node(const empc_ctrl* c, uint32_t node, uint32_t kind, uint32_t variant,
                           const double* theta, double move[2], int* clamped);

/* The step state, for tests and tools that check a step against another computation (the
 * online QP comparisons of the tests): whether a previous step exists and its mode (-1 after a
 * reset), the previous measurement, command and feedforward, and the FF model state. */
typedef struct empc_state {
  int have_prev, last_mode;
  double x_prev[2], u_prev[2], u_ff_prev[2], x_ff[2];
} empc_state;
empc_status empc_get_state(const empc_ctrl* c, empc_state* state);

const char* empc_status_name(empc_status s);

/* Off the ECU: the step with the corners' first moves supplied from outside.
 *
 * empc_step_with runs empc_step's rules on the blob's grid, node data and boxes (cell and
 * weights, variants, theta formed and clamped, the blend, ubar, the limits, the hold, the FF
 * model, the state) but asks the caller's law for the corner controllers' first moves instead
 * of locating theta in the blob's trees. A tool puts an online QP (or a reference evaluation) in
 * the corners' place and then differs from the explicit controller there and nowhere else.
 * empc_step does not go through it: on the ECU the step has no indirection. */

/* One corner controller of the step's grid cell, as the law is asked about it. */
typedef struct empc_corner {
  uint32_t node;       /* grid node: speed index * n_fuel + fuel index */
  uint32_t variant;    /* the tuning variant the step chose (0 or 1) */
  double weight;       /* bilinear weight in [0, 1], the four sum to 1; a law whose answers
                          cost may skip a corner of weight 0 (its move is multiplied by 0) */
  const double* theta; /* the corner's theta, clamped onto its controller's box (p entries) */
} empc_corner;

/* The first moves of the cell's four corner controllers of `kind` (0: FB, du_0 with p = 8;
 * 1: FF, ut_0 with p = 4): move[n] for corner[n]. levels[n] is what the law counts as tree
 * levels (0 when it has none; out->levels and out->macs count them as a descent's). Both arrive
 * zeroed. Returns 0, anything else fails the step. */
typedef int (*empc_corner_law)(void* ctx, uint32_t kind, const empc_corner corner[4],
                               double move[4][2], uint32_t levels[4]);

/* empc_step with `law` (given `ctx`) in the place of the blob's point location. When the law
 * fails, returns EMPC_E_LAW with `out` and the state untouched; otherwise as empc_step. */
empc_status empc_step_with(empc_ctrl* c, const empc_inputs* in, empc_outputs* out,
                           empc_corner_law law, void* ctx);

#ifdef __cplusplus
}
#endif

#endif /* EMPC_EMPC_H */
