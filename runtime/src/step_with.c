/* empc_step_with: the step's rules (step_rules.h) with the corners' first moves from a law the
 * caller supplies, for tools off the ECU (online QPs in the corners' place, C++ references). In
 * its own translation unit so that an ECU image that calls only empc_step links none of it. */
#include "step_rules.h"

empc_status empc_step_with(empc_ctrl* c, const empc_inputs* in, empc_outputs* out,
                           empc_corner_law law, void* ctx) {
  outside_law outside;
  if (c == NULL || in == NULL || out == NULL || law == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  outside.fn = law;
  outside.ctx = ctx;
  return c->scalar_type == EMPC_SCALAR_FLOAT32 ? step_typed(c, in, out, 1, &outside)
                                               : step_typed(c, in, out, 0, &outside);
}
