/* empc_init: the one place the blob is checked. Every value empc_step later reads is validated
 * here, so a step does no checks of the blob and cannot go wrong on a corrupted one. */
#include "blob_read.h"
#include "empc/blob_format.h"
#include "empc/crc32.h"

/* A table of `count` records of `stride` entries starting at `first` fits in `size` entries.
 * 64-bit arithmetic: the uint32 fields cannot overflow it. */
static int fits(uint32_t first, uint32_t count, uint32_t stride, uint32_t size) {
  return (uint64_t)first + (uint64_t)count * stride <= size;
}

static uint32_t hdr(const unsigned char* b, uint32_t field) {
  return empc_rd_u32(b + field);
}

static empc_status check_header(empc_ctrl* c, const unsigned char* b) {
  uint32_t f;
  uint64_t scalars_end, words_end;
  if (hdr(b, EMPC_H_HEADER_SIZE) != EMPC_BLOB_HEADER_SIZE) return EMPC_E_HEADER;
  c->scalar_type = hdr(b, EMPC_H_SCALAR_TYPE);
  if (c->scalar_type == EMPC_SCALAR_FLOAT64) {
    c->scalar_size = 8;
  } else if (c->scalar_type == EMPC_SCALAR_FLOAT32) {
    c->scalar_size = 4;
  } else {
    return EMPC_E_HEADER;
  }
  if (hdr(b, EMPC_H_NX) != EMPC_NX || hdr(b, EMPC_H_NU) != EMPC_NU ||
      hdr(b, EMPC_H_P_FB) != EMPC_P_FB || hdr(b, EMPC_H_P_FF) != EMPC_P_FF) {
    return EMPC_E_HEADER;
  }
  c->n_speed = hdr(b, EMPC_H_N_SPEED);
  c->n_fuel = hdr(b, EMPC_H_N_FUEL);
  c->n_ctrl = hdr(b, EMPC_H_N_CTRL);
  c->n_tree_nodes = hdr(b, EMPC_H_N_TREE_NODES);
  c->max_depth = hdr(b, EMPC_H_MAX_DEPTH);
  c->max_lat_laws = hdr(b, EMPC_H_MAX_LAT_LAWS);
  c->max_lat_terms = hdr(b, EMPC_H_MAX_LAT_TERMS);
  if (c->n_speed < 2 || c->n_speed > EMPC_MAX_AXIS || c->n_fuel < 2 || c->n_fuel > EMPC_MAX_AXIS ||
      c->n_ctrl < 1 || c->max_depth > EMPC_MAX_TREE_DEPTH) {
    return EMPC_E_HEADER;
  }
  /* the lattice bounds: within the runtime's limits, both zero (no lattice) or both not */
  if (c->max_lat_laws > EMPC_MAX_LATTICE_LAWS || c->max_lat_terms > EMPC_MAX_LATTICE_TERMS ||
      (c->max_lat_laws == 0) != (c->max_lat_terms == 0)) {
    return EMPC_E_HEADER;
  }
  for (f = EMPC_H_RESERVED; f < EMPC_BLOB_HEADER_SIZE; f += 4) {
    if (hdr(b, f) != 0) return EMPC_E_HEADER;
  }
  /* The two sections lie after the header, inside the blob, without overlapping. */
  c->n_scalars = hdr(b, EMPC_H_N_SCALARS);
  c->n_words = hdr(b, EMPC_H_N_WORDS);
  c->scalars_offset = hdr(b, EMPC_H_SCALARS_OFFSET);
  c->words_offset = hdr(b, EMPC_H_WORDS_OFFSET);
  scalars_end = (uint64_t)c->scalars_offset + (uint64_t)c->n_scalars * c->scalar_size;
  words_end = (uint64_t)c->words_offset + (uint64_t)c->n_words * 4u;
  if (c->scalars_offset < EMPC_BLOB_HEADER_SIZE || c->words_offset < EMPC_BLOB_HEADER_SIZE ||
      scalars_end > c->total_size || words_end > c->total_size ||
      !(scalars_end <= c->words_offset || words_end <= c->scalars_offset)) {
    return EMPC_E_RANGE;
  }
  /* Every table inside its section. */
  c->speed_axis = hdr(b, EMPC_H_SPEED_AXIS);
  c->fuel_axis = hdr(b, EMPC_H_FUEL_AXIS);
  c->limits = hdr(b, EMPC_H_LIMITS);
  c->node_scalars = hdr(b, EMPC_H_NODE_SCALARS);
  c->node_words = hdr(b, EMPC_H_NODE_WORDS);
  c->ctrl_words = hdr(b, EMPC_H_CTRL_WORDS);
  c->tree_words = hdr(b, EMPC_H_TREE_WORDS);
  c->n_lat_words = hdr(b, EMPC_H_N_LAT_WORDS);
  c->lat_words = hdr(b, EMPC_H_LAT_WORDS);
  c->lat_starts = hdr(b, EMPC_H_LAT_STARTS);
  if (!fits(c->speed_axis, c->n_speed, 1, c->n_scalars) ||
      !fits(c->fuel_axis, c->n_fuel, 1, c->n_scalars) || !fits(c->limits, 5, 1, c->n_scalars) ||
      !fits(c->node_scalars, c->n_speed * c->n_fuel, EMPC_NODE_SCALARS, c->n_scalars) ||
      !fits(c->node_words, c->n_speed * c->n_fuel, EMPC_NODE_WORDS, c->n_words) ||
      !fits(c->ctrl_words, c->n_ctrl, EMPC_CTRL_WORDS, c->n_words) ||
      !fits(c->tree_words, c->n_tree_nodes, EMPC_TREE_WORDS, c->n_words) ||
      !fits(c->lat_words, c->n_lat_words, 1, c->n_words) ||
      !fits(c->lat_starts, (c->n_lat_words + 31u) / 32u, 1, c->n_words)) {
    return EMPC_E_RANGE;
  }
  /* the bitmap right after the lattice table (0 without one), its bits past the table zero */
  if (c->lat_starts != (c->n_lat_words == 0 ? 0u : c->lat_words + c->n_lat_words)) {
    return EMPC_E_RANGE;
  }
  if ((c->n_lat_words & 31u) != 0 &&
      (empc_word(c, c->lat_starts + c->n_lat_words / 32u) >> (c->n_lat_words & 31u)) != 0) {
    return EMPC_E_LATTICE;
  }
  return EMPC_OK;
}

static empc_status check_numbers(const empc_ctrl* c) {
  uint32_t i;
  for (i = 0; i < c->n_scalars; ++i) {
    if (!empc_finite(empc_scalar(c, i))) return EMPC_E_VALUE;
  }
  for (i = 0; i + 1 < c->n_speed; ++i) {
    if (!(empc_scalar(c, c->speed_axis + i) < empc_scalar(c, c->speed_axis + i + 1))) {
      return EMPC_E_VALUE;
    }
  }
  for (i = 0; i + 1 < c->n_fuel; ++i) {
    if (!(empc_scalar(c, c->fuel_axis + i) < empc_scalar(c, c->fuel_axis + i + 1))) {
      return EMPC_E_VALUE;
    }
  }
  for (i = 0; i < EMPC_NU; ++i) {
    if (!(empc_scalar(c, c->limits + i) <= empc_scalar(c, c->limits + EMPC_NU + i))) {
      return EMPC_E_VALUE;
    }
  }
  if (!(empc_scalar(c, c->limits + 2 * EMPC_NU) > 0.0)) return EMPC_E_VALUE;
  return EMPC_OK;
}

/* A controller's tables, as its codes name them: hyperplanes, laws, and its lattice records (the
 * word index of the first and how many words); `lat_next` is the offset of the first record not
 * yet named, and most_* the largest counts of the records named so far. */
typedef struct ctrl_tables {
  uint32_t n_hp, n_laws, lat, n_lat, lat_next, most_laws, most_terms;
} ctrl_tables;

/* 16-bit entry i of the run of halves starting at word w (two per word, the first low). */
static uint32_t half(const empc_ctrl* c, uint32_t w, uint32_t i) {
  return (empc_word(c, w + i / 2u) >> (16u * (i & 1u))) & 0xFFFFu;
}

/* The lattice record at word w, with `avail` words left in its controller's table
 * (blob_format.h): counts within the header's bounds (so within EMPC_MAX_LATTICE_*), inside the
 * table, law indices below n_laws, masks nonzero and naming only its laws, unused halves zero.
 * Its size in words goes to *size, its counts raise t's most_laws and most_terms. */
static empc_status check_lattice(const empc_ctrl* c, uint32_t w, uint32_t avail, ctrl_tables* t,
                                 uint32_t* size) {
  const uint32_t head = empc_word(c, w);
  const uint32_t n = EMPC_LAT_N_LAWS(head);
  const uint32_t t0 = EMPC_LAT_N_TERMS(head, 0u), t1 = EMPC_LAT_N_TERMS(head, 1u);
  const uint32_t masks = w + 1u + (n + 1u) / 2u;
  uint32_t i;
  if ((head >> 24) != 0 || n < 1u || n > c->max_lat_laws || t0 < 1u || t1 < 1u ||
      t0 > c->max_lat_terms || t1 > c->max_lat_terms) {
    return EMPC_E_LATTICE;
  }
  if (EMPC_LAT_WORDS(n, t0, t1) > avail) return EMPC_E_RANGE;
  for (i = 0; i < n; ++i) {
    if (half(c, w + 1u, i) >= t->n_laws) return EMPC_E_INDEX;
  }
  if ((n & 1u) && half(c, w + 1u, n) != 0) return EMPC_E_LATTICE;
  for (i = 0; i < t0 + t1; ++i) {
    const uint32_t m = half(c, masks, i);
    if (m == 0 || (m >> n) != 0) return EMPC_E_LATTICE;
  }
  if (((t0 + t1) & 1u) && half(c, masks, t0 + t1) != 0) return EMPC_E_LATTICE;
  *size = EMPC_LAT_WORDS(n, t0, t1);
  if (n > t->most_laws) t->most_laws = n;
  if (t0 > t->most_terms) t->most_terms = t0;
  if (t1 > t->most_terms) t->most_terms = t1;
  return EMPC_OK;
}

/* Bit `at` of controller t's lattice words in the record-start bitmap (blob_format.h). */
static uint32_t starts_here(const empc_ctrl* c, const ctrl_tables* t, uint32_t at) {
  const uint32_t i = t->lat - c->lat_words + at; /* inside the lattice table: checked */
  return (empc_word(c, c->lat_starts + i / 32u) >> (i & 31u)) & 1u;
}

/* A lattice leaf's offset `at` names the start of a record (blob_format.h). Records are stored
 * in the order the breadth-first walk first names them, so a new record must start at
 * t->lat_next: it is checked there, once, with its bits in the record-start bitmap (set at its
 * first word, clear at the others), and the next one starts after it. A record named again
 * (identical records are stored once) lies before t->lat_next, where every word's bit has been
 * checked, so a set bit proves `at` is a record's start: one test, where walking the records
 * would cost those before it (735 M record headers on the blocks-1, 2 whole grid). */
static empc_status check_lattice_leaf(const empc_ctrl* c, uint32_t at, ctrl_tables* t) {
  uint32_t size = 0, i;
  empc_status s;
  if (at < t->lat_next) return starts_here(c, t, at) ? EMPC_OK : EMPC_E_INDEX;
  if (at != t->lat_next || at >= t->n_lat) return EMPC_E_INDEX;
  s = check_lattice(c, t->lat + at, t->n_lat - at, t, &size);
  if (s != EMPC_OK) return s;
  for (i = 0; i < size; ++i) {
    if (starts_here(c, t, at + i) != (i == 0 ? 1u : 0u)) return EMPC_E_LATTICE;
  }
  t->lat_next += size;
  return EMPC_OK;
}

/* A child's code as the runtime holds it (blob_format.h): a leaf names a law below n_laws or a
 * valid lattice record of its controller (checked where the code points, so a step reads only
 * what was checked); a split names a hyperplane below n_hp, has no high bits, and is counted in
 * *splits. */
static empc_status check_code(const empc_ctrl* c, uint32_t code, ctrl_tables* t, uint32_t* splits) {
  if ((code & (EMPC_TREE_LEAF | EMPC_TREE_LATTICE)) == (EMPC_TREE_LEAF | EMPC_TREE_LATTICE))
    return check_lattice_leaf(c, EMPC_TREE_PAYLOAD(code), t);
  if (code & EMPC_TREE_LEAF) return EMPC_TREE_PAYLOAD(code) < t->n_laws ? EMPC_OK : EMPC_E_INDEX;
  if (code > EMPC_TREE_MAX_CODE) return EMPC_E_TREE; /* a split's high bits are zero */
  if (code >= t->n_hp) return EMPC_E_INDEX;
  ++*splits;
  return EMPC_OK;
}

/* One pass over a controller's split records, stored breadth-first: each split's first split
 * child must be the next split not yet named (so the splits are numbered 0, 1, 2, ... in the
 * order they are named, the root's first) and each split must have been named before it is
 * reached, so every split is named exactly once, by the root's record or by a split stored before
 * it: one tree, every child after its parent. The depth follows from where each level ends. Needs
 * no memory and proves the descent in empc_step ends at a leaf within `depth` levels. The lattice
 * records are checked as they are first named, and must all be named. */
static empc_status check_tree(const empc_ctrl* c, uint32_t rec, ctrl_tables* t, uint32_t* depth) {
  const uint32_t n = empc_word(c, rec + EMPC_C_N_SPLITS);
  const uint32_t first = empc_word(c, rec + EMPC_C_SPLIT_FIRST);
  const uint32_t root = empc_word(c, rec + EMPC_C_ROOT);
  uint32_t i, next = 0, level_end = 0, levels = 0;
  empc_status s;
  if (root > EMPC_TREE_MAX_ROOT) return EMPC_E_TREE;
  s = check_code(c, root, t, &next);
  if (s != EMPC_OK) return s;
  for (i = 0; i < n; ++i) {
    const uint32_t w = c->tree_words + (first + i) * EMPC_TREE_WORDS;
    const uint32_t w0 = empc_word(c, w), codes = empc_word(c, w + 1);
    uint32_t kids = 0;
    if (i >= next) return EMPC_E_TREE; /* never named: not part of the tree */
    if (i == level_end) {              /* a level begins; it ends where its parents' names end */
      ++levels;
      level_end = next;
    }
    s = check_code(c, EMPC_TREE_CODE(w0, codes, 0u), t, &kids);
    if (s == EMPC_OK) s = check_code(c, EMPC_TREE_CODE(w0, codes, 1u), t, &kids);
    if (s != EMPC_OK) return s;
    /* the first split child is the next one to be named; two leaves name none (its index 0) */
    if ((w0 & EMPC_TREE_CHILD_MASK) != (kids > 0 ? next : 0u)) return EMPC_E_TREE;
    next += kids;
  }
  if (next != n) return EMPC_E_TREE; /* a split named but not stored, or stored but never named */
  if (t->lat_next != t->n_lat) return EMPC_E_LATTICE; /* a record no leaf names */
  *depth = levels;
  return EMPC_OK;
}

static empc_status check_controllers(const empc_ctrl* c) {
  uint32_t k, m, deepest = 0, most_laws = 0, most_terms = 0;
  for (k = 0; k < c->n_ctrl; ++k) {
    const uint32_t w = c->ctrl_words + k * EMPC_CTRL_WORDS;
    const uint32_t p = empc_word(c, w + EMPC_C_P);
    const uint32_t n_splits = empc_word(c, w + EMPC_C_N_SPLITS);
    const uint32_t box = empc_word(c, w + EMPC_C_BOX);
    const uint32_t lat_from = empc_word(c, w + EMPC_C_LAT_FIRST); /* from the record */
    uint32_t depth = 0;
    ctrl_tables t;
    empc_status s;
    t.n_hp = empc_word(c, w + EMPC_C_N_HP);
    t.n_laws = empc_word(c, w + EMPC_C_N_LAWS);
    t.n_lat = empc_word(c, w + EMPC_C_N_LAT_WORDS);
    t.lat_next = t.most_laws = t.most_terms = 0;
    if (p != EMPC_P_FB && p != EMPC_P_FF) return EMPC_E_HEADER;
    if (t.n_laws < 1) return EMPC_E_TREE;
    if (!fits(empc_word(c, w + EMPC_C_SPLIT_FIRST), n_splits, 1, c->n_tree_nodes) ||
        !fits(empc_word(c, w + EMPC_C_HP_FIRST), t.n_hp, p + 1, c->n_scalars) ||
        !fits(empc_word(c, w + EMPC_C_LAW_FIRST), t.n_laws, EMPC_NU * (p + 1), c->n_scalars) ||
        !fits(box, 2, p, c->n_scalars)) {
      return EMPC_E_RANGE;
    }
    /* its lattice words inside the lattice table (so below n_words), the field 0 without any */
    t.lat = (uint32_t)((uint64_t)w + lat_from);
    if (t.n_lat == 0
            ? lat_from != 0
            : (uint64_t)w + lat_from < c->lat_words ||
                  (uint64_t)w + lat_from + t.n_lat > (uint64_t)c->lat_words + c->n_lat_words) {
      return EMPC_E_RANGE;
    }
    for (m = 0; m < p; ++m) {
      if (!(empc_scalar(c, box + m) <= empc_scalar(c, box + p + m))) return EMPC_E_VALUE;
    }
    s = check_tree(c, w, &t, &depth);
    if (s != EMPC_OK) return s;
    if (t.most_laws > most_laws) most_laws = t.most_laws;
    if (t.most_terms > most_terms) most_terms = t.most_terms;
    if (depth != empc_word(c, w + EMPC_C_DEPTH)) return EMPC_E_TREE;
    if (depth > deepest) deepest = depth;
  }
  /* the header's bounds are the blob's own worst case, not just above it */
  if (most_laws != c->max_lat_laws || most_terms != c->max_lat_terms) return EMPC_E_LATTICE;
  return deepest == c->max_depth ? EMPC_OK : EMPC_E_TREE;
}

static empc_status check_nodes(const empc_ctrl* c) {
  const uint32_t n_nodes = c->n_speed * c->n_fuel;
  uint32_t i, v;
  for (i = 0; i < n_nodes; ++i) {
    const uint32_t w = c->node_words + i * EMPC_NODE_WORDS;
    if (empc_word(c, w + EMPC_NW_FLAGS) & ~EMPC_NODE_FEASIBLE) return EMPC_E_VALUE;
    for (v = 0; v < 2; ++v) {
      const uint32_t fb = empc_word(c, w + EMPC_NW_FB + v);
      const uint32_t ff = empc_word(c, w + EMPC_NW_FF + v);
      if (fb >= c->n_ctrl || ff >= c->n_ctrl) return EMPC_E_INDEX;
      /* each slot must name a controller of its kind */
      if (empc_word(c, c->ctrl_words + fb * EMPC_CTRL_WORDS + EMPC_C_P) != EMPC_P_FB ||
          empc_word(c, c->ctrl_words + ff * EMPC_CTRL_WORDS + EMPC_C_P) != EMPC_P_FF) {
        return EMPC_E_INDEX;
      }
    }
  }
  return EMPC_OK;
}

static empc_status validate(empc_ctrl* c, const unsigned char* b, size_t len) {
  empc_status s;
  if (len < EMPC_BLOB_HEADER_SIZE) return EMPC_E_TRUNCATED;
  if (hdr(b, EMPC_H_MAGIC) != EMPC_BLOB_MAGIC) return EMPC_E_MAGIC;
  if (hdr(b, EMPC_H_VERSION) != EMPC_BLOB_VERSION) return EMPC_E_VERSION;
  c->total_size = hdr(b, EMPC_H_TOTAL_SIZE);
  if (c->total_size < EMPC_BLOB_HEADER_SIZE || c->total_size > len) return EMPC_E_TRUNCATED;
  if (empc_crc32(0, b + EMPC_H_CRC_START, c->total_size - EMPC_H_CRC_START) !=
      hdr(b, EMPC_H_CRC32)) {
    return EMPC_E_CRC;
  }
  c->blob = b;
  s = check_header(c, b);
  if (s == EMPC_OK) s = check_numbers(c);
  if (s == EMPC_OK) s = check_controllers(c);
  if (s == EMPC_OK) s = check_nodes(c);
  return s;
}

empc_status empc_init(empc_ctrl* c, const void* blob, size_t len) {
  empc_status s;
  if (c == NULL) return EMPC_E_NULL;
  memset(c, 0, sizeof *c);
  if (blob == NULL) return EMPC_E_NULL;
  s = validate(c, (const unsigned char*)blob, len);
  if (s != EMPC_OK) {
    memset(c, 0, sizeof *c);
    return s;
  }
  c->ready = EMPC_READY;
  empc_reset(c);
  return EMPC_OK;
}

empc_status empc_get_info(const empc_ctrl* c, empc_info* info) {
  if (c == NULL || info == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  info->scalar_type = c->scalar_type;
  info->n_speed = c->n_speed;
  info->n_fuel = c->n_fuel;
  info->n_ctrl = c->n_ctrl;
  info->n_tree_nodes = c->n_tree_nodes;
  info->max_depth = c->max_depth;
  info->max_lattice_laws = c->max_lat_laws;
  info->max_lattice_terms = c->max_lat_terms;
  info->total_size = c->total_size;
  info->speed_min = empc_scalar(c, c->speed_axis);
  info->speed_max = empc_scalar(c, c->speed_axis + c->n_speed - 1);
  info->fuel_min = empc_scalar(c, c->fuel_axis);
  info->fuel_max = empc_scalar(c, c->fuel_axis + c->n_fuel - 1);
  return EMPC_OK;
}
