#ifndef EMPC_BLOB_FORMAT_H
#define EMPC_BLOB_FORMAT_H
/* The controller blob: the binary form of explicit::ControllerTable, written by
 * explicit/blob/blob_writer.cpp and read in place by the runtime. docs/blob.md explains the
 * choices.
 *
 * Everything is little-endian. The blob has three parts:
 *
 *   [header, EMPC_BLOB_HEADER_SIZE bytes][scalar section][word section]
 *
 * - The scalar section holds every real number, each as float64 or float32 (the header's
 *   scalar_type), so one blob is all one precision. Scalars are addressed by index.
 * - The word section holds every integer as a uint32, addressed by index.
 * A blob may be followed by padding (flash images are padded to pages): the reader uses
 * total_size, not the buffer length, once the buffer is at least that long.
 *
 * Header (all fields uint32, byte offsets given by EMPC_H_*):
 *   magic "EMPC", version, total_size, crc32 of bytes [16, total_size) (the rest of the header
 *   and all the data, so counts and offsets are covered too), header_size, scalar_type, the
 *   dimensions nx, nu, p_fb, p_ff, the grid size n_speed x n_fuel, the number of controllers and
 *   of split records (tree nodes with a hyperplane), the sizes and byte offsets of the two
 * sections, the index of each table inside its section, the deepest tree, the lattice table's
 * size and index and the most laws and terms of one lattice leaf (0 without lattice leaves: what
 * a step's static worst case needs), and reserved words that must be zero.
 *
 * Scalar tables (indices into the scalar section):
 *   speed axis [n_speed] rpm, fuel axis [n_fuel] mg/cycle, both strictly increasing;
 *   limits [5]: u_min[2], u_max[2], dt;
 *   node scalars [n_nodes][EMPC_NODE_SCALARS]: x_ss[2], u_ss[2], A[2][2], B[2][2] (row-major),
 *     Bf[2], x_egr_split (variant 1 applies when the measured x_egr >= x_egr_split);
 *   each controller's box (theta_lb[p], theta_ub[p]), its hyperplanes ([p] coefficients then the
 *     offset b: a' theta <= b goes left), and its laws (K [nu][p] row-major, then k [nu]).
 *
 * Word tables (indices into the word section):
 *   node words [n_nodes][EMPC_NODE_WORDS]: flags (bit 0: feasible), fb controller of variant 0
 *     and 1, ff controller of variant 0 and 1 (a point with one variant names it twice);
 *   controller records [n_ctrl][EMPC_CTRL_WORDS] (EMPC_C_* fields);
 *   split records [n_tree_nodes][EMPC_TREE_WORDS], each controller's contiguous;
 *   lattice records (variable size, below), each controller's contiguous;
 *   the record-start bitmap [(n_lat_words + 31) / 32], right after the lattice table (its index
 *     0 without lattice records): bit i (word i / 32, bit i % 32) is set
 *     exactly where word i of the lattice table starts a record, and the bits past n_lat_words
 *     are zero. Only empc_init reads it: it proves each lattice code names a record's start in
 *     one test, where walking the records (without memory) would cost the records before it.
 *
 * Trees are stored breadth-first, one record per split (internal node); leaves are not stored
 * as nodes but named in their parent. A split record is two words (version 5):
 *   word 0: bits 0..23 (EMPC_TREE_CHILD_MASK) the index (from the controller's first split) of
 *     its first child that is a split: the left child if it is one, else the right; 0 when both
 *     children are leaves. Bits 24..27 the high bits of the left child's leaf payload, bits
 *     28..31 those of the right child's (zero for a child that is a split);
 *   word 1: the children's 16-bit codes, the left child's in bits 0..15, the right child's in
 *     16..31.
 * A child's code, as the runtime holds it, is its 16 bits with its 4 high bits from word 0 in
 * bits 16..19 (EMPC_TREE_CODE); a leaf's payload is its code's bits 0..13 and, above them, its
 * high bits (EMPC_TREE_PAYLOAD): 18 bits. A code is one of
 *   EMPC_TREE_LEAF | the index of the leaf's law (below n_laws, at most EMPC_TREE_MAX_LEAF),
 *   EMPC_TREE_LEAF | EMPC_TREE_LATTICE | the word offset of the leaf's lattice record from the
 *     controller's first lattice word (the start of one of its records, at most
 *     EMPC_TREE_MAX_LEAF),
 *   for a child that is a split, the index of the hyperplane that child tests (below n_hp, at
 *     most EMPC_TREE_MAX_CODE; its high bits zero).
 * Why the high bits live in word 0: the child index never needs 32 bits, and word 0 is read with
 * word 1 (one 8-byte record), so 18-bit payloads cost no extra load (version 4's 14-bit payloads
 * capped a controller at 16 384 laws and 16 384 lattice words).
 * The right child, when a split, is
 * at word 0 plus 1 if the left child is a split too (two split children are adjacent). The
 * controller record names the root by its code (EMPC_C_ROOT); a root that is a split is split 0.
 * Why the child's hyperplane lives in its parent: a descent that has read a split's record knows
 * both where its children's records are and which hyperplanes they test, so it can fetch both at
 * once. Had each split named its own hyperplane, the hyperplane's address would only be known
 * once the split's record had arrived: two dependent memory accesses per level instead of one.
 * Breadth-first means: the splits are numbered in the order their parents name them, the root's
 * first, so a split's first split child is the number of splits named before it, the top levels
 * share cache lines, every child lies after its parent, and a reader proves in one pass, without
 * memory, that the records form one tree and finds its depth.
 * Hyperplanes are deduplicated per controller and numbered in order of first use breadth-first,
 * so the hyperplanes of the top levels are contiguous too. So are lattice records: identical
 * records of a controller are stored once (several leaves name one record), and a record is
 * stored where the breadth-first order first names it, so a reader proves in one pass (with the
 * record-start bitmap) that every lattice code names the start of a record and that every
 * record is named.
 *
 * A lattice leaf (since version 4) evaluates the few laws of its cell and combines them in max-min
 * form: u_j = max over the masks m of output j of (min over the bits i of m of law laws[i]'s row
 * j). Its record, in words: header: bits 0..7 the number of laws n (1..EMPC_MAX_LATTICE_LAWS),
 * bits 8..15 the masks of output 0, bits 16..23 those of output 1 (each 1..EMPC_MAX_LATTICE_TERMS),
 * bits 24..31 zero; (n + 1) / 2 words of law indices (below the controller's n_laws), 16 bits each,
 * two per word (the first in bits 0..15); an unused last half is zero; (T0 + T1 + 1) / 2 words of
 * masks, 16 bits each, two per word: output 0's, then output 1's; each mask nonzero with no bit at
 * or above n; an unused last half is zero. A leaf code names the record by its word offset, not by
 * an index into a directory, so a descent that reaches the leaf reads the record at once (one
 * dependent load less when cold). */

#define EMPC_BLOB_MAGIC 0x43504D45u /* the bytes 'E' 'M' 'P' 'C' read as a little-endian uint32 */
#define EMPC_BLOB_VERSION 5u
#define EMPC_BLOB_HEADER_SIZE 128u

#define EMPC_SCALAR_FLOAT64 1u
#define EMPC_SCALAR_FLOAT32 2u

/* The model's fixed dimensions (docs/conventions.md). */
#define EMPC_NX 2
#define EMPC_NU 2
#define EMPC_P_FB 8 /* theta_fb = [dx, e, x_prev, ubar_prev] */
#define EMPC_P_FF 4 /* theta_ff = [xt, rt] */
#define EMPC_P_MAX 8

/* Header fields: byte offsets of uint32 values. */
#define EMPC_H_MAGIC 0u
#define EMPC_H_VERSION 4u
#define EMPC_H_TOTAL_SIZE 8u
#define EMPC_H_CRC32 12u
#define EMPC_H_CRC_START 16u /* the CRC covers [EMPC_H_CRC_START, total_size) */
#define EMPC_H_HEADER_SIZE 16u
#define EMPC_H_SCALAR_TYPE 20u
#define EMPC_H_NX 24u
#define EMPC_H_NU 28u
#define EMPC_H_P_FB 32u
#define EMPC_H_P_FF 36u
#define EMPC_H_N_SPEED 40u
#define EMPC_H_N_FUEL 44u
#define EMPC_H_N_CTRL 48u
#define EMPC_H_N_TREE_NODES 52u /* split records, all controllers */
#define EMPC_H_N_SCALARS 56u
#define EMPC_H_N_WORDS 60u
#define EMPC_H_SCALARS_OFFSET 64u /* bytes from the blob start */
#define EMPC_H_WORDS_OFFSET 68u   /* bytes from the blob start */
#define EMPC_H_SPEED_AXIS 72u     /* scalar index */
#define EMPC_H_FUEL_AXIS 76u      /* scalar index */
#define EMPC_H_LIMITS 80u         /* scalar index */
#define EMPC_H_NODE_SCALARS 84u   /* scalar index */
#define EMPC_H_NODE_WORDS 88u     /* word index */
#define EMPC_H_CTRL_WORDS 92u     /* word index */
#define EMPC_H_TREE_WORDS 96u     /* word index */
#define EMPC_H_MAX_DEPTH 100u     /* deepest tree (levels of hyperplanes), checked by the reader */
#define EMPC_H_N_LAT_WORDS 104u   /* words of the lattice table, all controllers (0: none) */
#define EMPC_H_LAT_WORDS 108u     /* word index of the lattice table (0 when it is empty) */
#define EMPC_H_MAX_LAT_LAWS 112u  /* most laws of one lattice record (0 without lattices) */
#define EMPC_H_MAX_LAT_TERMS 116u /* most masks of one output of one lattice record (0: none) */
#define EMPC_H_LAT_STARTS 120u    /* word index of the record-start bitmap (0 when it is empty) */
#define EMPC_H_RESERVED 124u      /* reserved words up to the header's end, all zero */

/* Per-node scalar record. */
#define EMPC_NODE_SCALARS 15
#define EMPC_NS_X_SS 0
#define EMPC_NS_U_SS 2
#define EMPC_NS_A 4
#define EMPC_NS_B 8
#define EMPC_NS_BF 12
#define EMPC_NS_X_EGR_SPLIT 14

/* Per-node word record. */
#define EMPC_NODE_WORDS 5
#define EMPC_NW_FLAGS 0
#define EMPC_NW_FB 1 /* two words: variant 0, variant 1 */
#define EMPC_NW_FF 3 /* two words: variant 0, variant 1 */
#define EMPC_NODE_FEASIBLE 1u

/* Controller record. */
#define EMPC_CTRL_WORDS 12
#define EMPC_C_P 0           /* parameter dimension: EMPC_P_FB or EMPC_P_FF */
#define EMPC_C_N_SPLITS 1    /* split records (internal nodes); 0 for a tree that is one leaf */
#define EMPC_C_SPLIT_FIRST 2 /* index of its first split record in the split table */
#define EMPC_C_N_HP 3        /* hyperplanes */
#define EMPC_C_HP_FIRST 4    /* scalar index of the first hyperplane, p + 1 scalars each */
#define EMPC_C_N_LAWS 5
#define EMPC_C_LAW_FIRST 6 /* scalar index of the first law, nu * (p + 1) scalars each */
#define EMPC_C_BOX 7       /* scalar index of theta_lb[p] followed by theta_ub[p] */
#define EMPC_C_DEPTH 8     /* levels of hyperplanes from the root to its deepest leaf */
#define EMPC_C_ROOT 9      /* the root's code: its hyperplane (split 0), or a leaf's code */
#define EMPC_C_LAT_FIRST \
  10 /* its first lattice word, in words from this record's first (0 without) */
#define EMPC_C_N_LAT_WORDS 11 /* words of its lattice records; 0 without lattice leaves */

/* Split record: the first split child's index and the children's high bits, then the two
 * children's 16-bit codes. */
#define EMPC_TREE_WORDS 2
#define EMPC_TREE_LEAF 0x8000u           /* a code's leaf flag */
#define EMPC_TREE_LATTICE 0x4000u        /* with EMPC_TREE_LEAF: the payload is a lattice offset */
#define EMPC_TREE_MAX_CODE 0x7FFFu       /* largest hyperplane index a code holds */
#define EMPC_TREE_CHILD_MASK 0x00FFFFFFu /* word 0's first split child */
#define EMPC_TREE_HIGH_SHIFT 24u         /* word 0's high bits: left at 24..27, right at 28..31 */
#define EMPC_TREE_LOW_BITS 14u           /* payload bits in a 16-bit code */
#define EMPC_TREE_MAX_LEAF 0x3FFFFu /* largest law index or lattice offset a leaf's code holds */
#define EMPC_TREE_MAX_ROOT 0xFFFFFu /* largest root code (16 bits and 4 high bits) */
/* The code of child `side` (0 left, 1 right) of the split record whose words are w0, w1. */
#define EMPC_TREE_CODE(w0, w1, side)      \
  ((((w1) >> (16u * (side))) & 0xFFFFu) | \
   ((((w0) >> (EMPC_TREE_HIGH_SHIFT + 4u * (side))) & 0xFu) << 16))
/* A leaf code's payload: its law index or lattice offset. */
#define EMPC_TREE_PAYLOAD(code) \
  (((code) & ((1u << EMPC_TREE_LOW_BITS) - 1u)) | (((code) >> 16) << EMPC_TREE_LOW_BITS))

/* Lattice record header: the number of laws and each output's number of masks. */
#define EMPC_LAT_N_LAWS(head) ((head)&0xFFu)
#define EMPC_LAT_N_TERMS(head, j) (((head) >> (8u + 8u * (j))) & 0xFFu)
#define EMPC_LAT_WORDS(n, t0, t1) (1u + ((n) + 1u) / 2u + ((t0) + (t1) + 1u) / 2u)

/* Bounds the reader enforces (so every loop has a fixed worst case). */
#define EMPC_MAX_AXIS 64          /* points per grid axis */
#define EMPC_MAX_TREE_DEPTH 256   /* levels of a tree */
#define EMPC_MAX_LATTICE_LAWS 16  /* laws of one lattice leaf (a mask has 16 bits) */
#define EMPC_MAX_LATTICE_TERMS 64 /* masks of one output of one lattice leaf */

#endif /* EMPC_BLOB_FORMAT_H */
