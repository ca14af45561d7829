/* The packed region's spring pass in C (engine.md, session 34): what the gather costs.

   The force pass of tissue.region._packed_steps without the damping, contacts and update: per
   node the spring forces and energy over its CSR row, four entries per AVX2 vector (entry j of
   the row's first multiple of four in lane j mod 4, the rest scalar, as LLVM compiles the
   kernel). Three gathers of the neighbours' positions, timed alternating (thread CPU, 20 passes
   a round, median [min-max] ns per node):

   * scalar: three scalar loads per entry into the lanes (the kernel's code);
   * padded: positions padded to four doubles, one 256-bit load per entry and a 4x4 transpose;
   * two_rows: two nodes' rows in one loop (two independent chains: more work in flight).

   Built with -DNO_SQRT / -DNO_DIV the vector loop's square root / division become nothing / a
   multiplication (bounds: the forces are then wrong). Argument 2, if given, folds every
   neighbour index modulo it, and argument 3 (a power of two) the rows, so that every pass
   reads the first rows' entries again: with both small, all the data is in L1 and L2 (does
   the pass wait on memory?).

   Inputs from `ab_region_rsqrt.py --dump DIR` (the room's region after 50 cycles):
       gcc -O2 -mavx2 -mfma -o /tmp/region_gather docs/performance/region_gather.c -lm
       (cd DIR && nice /tmp/region_gather 40)                                                  */
#include <immintrin.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef NO_SQRT
#define SQRT(x) (x)
#else
#define SQRT(x) _mm256_sqrt_pd(x)
#endif
#ifdef NO_DIV
#define DIV(a, b) _mm256_mul_pd(a, b)
#else
#define DIV(a, b) _mm256_div_pd(a, b)
#endif

static int K, N, E;
static uint64_t *off;
static uint32_t *nbr;
static double *kk, *LL, *p3, *p4, *F;
static int row_mask = -1;

static void *input(const char *name, size_t size) {
    FILE *f = fopen(name, "rb");
    void *p = malloc(size);
    if (!f || fread(p, 1, size, f) != size) { fprintf(stderr, "cannot read %s\n", name); exit(1); }
    fclose(f);
    return p;
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static inline double hsum(__m256d v) {
    __m128d lo = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
    return _mm_cvtsd_f64(_mm_add_sd(lo, _mm_unpackhi_pd(lo, lo)));
}

/* One vector of four entries from differences dx, dy, dz into the row's accumulators. */
#define SPRINGS(e, dx, dy, dz, fx, fy, fz, w) do { \
    __m256d r2 = _mm256_fmadd_pd(dz, dz, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dx, dx))); \
    __m256d len = SQRT(r2); \
    __m256d ext = _mm256_sub_pd(len, _mm256_loadu_pd(LL + (e))); \
    __m256d kext = _mm256_mul_pd(_mm256_loadu_pd(kk + (e)), ext); \
    w = _mm256_fmadd_pd(_mm256_mul_pd(_mm256_set1_pd(0.25), ext), kext, w); \
    __m256d s = DIV(kext, len); \
    fx = _mm256_fmadd_pd(dx, s, fx); fy = _mm256_fmadd_pd(dy, s, fy); \
    fz = _mm256_fmadd_pd(dz, s, fz); } while (0)

#define SCALAR_GATHER(e, X, Y, Z, fx, fy, fz, w) do { \
    const double *b0 = p3 + 3 * (size_t)nbr[e], *b1 = p3 + 3 * (size_t)nbr[(e) + 1]; \
    const double *b2 = p3 + 3 * (size_t)nbr[(e) + 2], *b3 = p3 + 3 * (size_t)nbr[(e) + 3]; \
    __m256d dx = _mm256_sub_pd(_mm256_set_pd(b3[0], b2[0], b1[0], b0[0]), X); \
    __m256d dy = _mm256_sub_pd(_mm256_set_pd(b3[1], b2[1], b1[1], b0[1]), Y); \
    __m256d dz = _mm256_sub_pd(_mm256_set_pd(b3[2], b2[2], b1[2], b0[2]), Z); \
    SPRINGS(e, dx, dy, dz, fx, fy, fz, w); } while (0)

/* The row's remainder in order, then its sums stored; returns the row's energy. */
static double finish(int a, const double *p, int stride, uint64_t e, uint64_t end, __m256d fx,
                     __m256d fy, __m256d fz, __m256d w) {
    double xa = p[stride * a], ya = p[stride * a + 1], za = p[stride * a + 2];
    double sx = hsum(fx), sy = hsum(fy), sz = hsum(fz), sw = hsum(w);
    for (; e < end; e++) {
        const double *b = p + stride * (size_t)nbr[e];
        double dx = b[0] - xa, dy = b[1] - ya, dz = b[2] - za;
        double len = sqrt(dx * dx + dy * dy + dz * dz), ext = len - LL[e], s = kk[e] * ext / len;
        sw += 0.25 * kk[e] * ext * ext;
        sx += s * dx; sy += s * dy; sz += s * dz;
    }
    F[3 * a] = sx; F[3 * a + 1] = sy; F[3 * a + 2] = sz;
    return sw;
}

static double scalar(void) {
    double energy = 0;
    for (int row = 0; row < K; row++) {
        int a = row & row_mask;
        __m256d X = _mm256_set1_pd(p3[3 * a]), Y = _mm256_set1_pd(p3[3 * a + 1]);
        __m256d Z = _mm256_set1_pd(p3[3 * a + 2]);
        __m256d fx = _mm256_setzero_pd(), fy = fx, fz = fx, w = fx;
        uint64_t e = off[a], end = off[a + 1], m = e + ((end - e) & ~3ull);
        for (; e < m; e += 4) SCALAR_GATHER(e, X, Y, Z, fx, fy, fz, w);
        energy += finish(a, p3, 3, e, end, fx, fy, fz, w);
    }
    return energy;
}

static double padded(void) {
    double energy = 0;
    for (int row = 0; row < K; row++) {
        int a = row & row_mask;
        __m256d X = _mm256_set1_pd(p4[4 * a]), Y = _mm256_set1_pd(p4[4 * a + 1]);
        __m256d Z = _mm256_set1_pd(p4[4 * a + 2]);
        __m256d fx = _mm256_setzero_pd(), fy = fx, fz = fx, w = fx;
        uint64_t e = off[a], end = off[a + 1], m = e + ((end - e) & ~3ull);
        for (; e < m; e += 4) {
            __m256d r0 = _mm256_loadu_pd(p4 + 4 * (size_t)nbr[e]);
            __m256d r1 = _mm256_loadu_pd(p4 + 4 * (size_t)nbr[e + 1]);
            __m256d r2 = _mm256_loadu_pd(p4 + 4 * (size_t)nbr[e + 2]);
            __m256d r3 = _mm256_loadu_pd(p4 + 4 * (size_t)nbr[e + 3]);
            __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
            __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
            __m256d dx = _mm256_sub_pd(_mm256_permute2f128_pd(t0, t2, 0x20), X);
            __m256d dy = _mm256_sub_pd(_mm256_permute2f128_pd(t1, t3, 0x20), Y);
            __m256d dz = _mm256_sub_pd(_mm256_permute2f128_pd(t0, t2, 0x31), Z);
            SPRINGS(e, dx, dy, dz, fx, fy, fz, w);
        }
        energy += finish(a, p4, 4, e, end, fx, fy, fz, w);
    }
    return energy;
}

static double two_rows(void) {
    double energy = 0;
    int a = 0;
    for (; a + 1 < K; a += 2) {
        int row = a;
        a &= row_mask;
        __m256d Xa = _mm256_set1_pd(p3[3 * a]), Ya = _mm256_set1_pd(p3[3 * a + 1]);
        __m256d Za = _mm256_set1_pd(p3[3 * a + 2]), Xb = _mm256_set1_pd(p3[3 * a + 3]);
        __m256d Yb = _mm256_set1_pd(p3[3 * a + 4]), Zb = _mm256_set1_pd(p3[3 * a + 5]);
        __m256d fxa = _mm256_setzero_pd(), fya = fxa, fza = fxa, wa = fxa;
        __m256d fxb = fxa, fyb = fxa, fzb = fxa, wb = fxa;
        uint64_t ea = off[a], eb = off[a + 1], endb = off[a + 2];
        uint64_t ma = (eb - ea) & ~3ull, mb = (endb - eb) & ~3ull, j = 0;
        for (; j < ma && j < mb; j += 4) {
            SCALAR_GATHER(ea + j, Xa, Ya, Za, fxa, fya, fza, wa);
            SCALAR_GATHER(eb + j, Xb, Yb, Zb, fxb, fyb, fzb, wb);
        }
        for (uint64_t i = j; i < ma; i += 4) SCALAR_GATHER(ea + i, Xa, Ya, Za, fxa, fya, fza, wa);
        for (uint64_t i = j; i < mb; i += 4) SCALAR_GATHER(eb + i, Xb, Yb, Zb, fxb, fyb, fzb, wb);
        energy += finish(a, p3, 3, ea + ma, eb, fxa, fya, fza, wa);
        energy += finish(a + 1, p3, 3, eb + mb, endb, fxb, fyb, fzb, wb);
        a = row;
    }
    for (; a < K; a++) {
        __m256d X = _mm256_set1_pd(p3[3 * a]), Y = _mm256_set1_pd(p3[3 * a + 1]);
        __m256d Z = _mm256_set1_pd(p3[3 * a + 2]);
        __m256d fx = _mm256_setzero_pd(), fy = fx, fz = fx, w = fx;
        uint64_t e = off[a], end = off[a + 1], m = e + ((end - e) & ~3ull);
        for (; e < m; e += 4) SCALAR_GATHER(e, X, Y, Z, fx, fy, fz, w);
        energy += finish(a, p3, 3, e, end, fx, fy, fz, w);
    }
    return energy;
}

static int by_value(const void *x, const void *y) {
    double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

int main(int argc, char **argv) {
    FILE *f = fopen("meta.txt", "r");
    if (!f || fscanf(f, "%d %d %d", &K, &N, &E) != 3) {
        fprintf(stderr, "no meta.txt\n");
        return 1;
    }
    fclose(f);
    off = input("offset.bin", 8 * (size_t)(K + 1));
    nbr = input("neighbour.bin", 4 * (size_t)E);
    kk = input("stiffness.bin", 8 * (size_t)E);
    LL = input("rest_length.bin", 8 * (size_t)E);
    p3 = input("position.bin", 24 * (size_t)N);
    if (argc > 2) for (int i = 0; i < E; i++) nbr[i] %= (uint32_t)atoi(argv[2]);
    if (argc > 3) row_mask = atoi(argv[3]) - 1;
    p4 = aligned_alloc(32, 32 * (size_t)N);
    for (int i = 0; i < N; i++) { memcpy(p4 + 4 * i, p3 + 3 * i, 24); p4[4 * i + 3] = 0; }
    F = malloc(24 * (size_t)K);
    double *first = malloc(24 * (size_t)K);
    const char *names[3] = {"scalar", "padded", "two_rows"};
    double (*passes[3])(void) = {scalar, padded, two_rows};
    double energy[3];
    for (int v = 0; v < 3; v++) {
        energy[v] = passes[v]();
        if (v == 0) memcpy(first, F, 24 * (size_t)K);
        printf("%s: forces %s, energy %.17g\n", names[v],
               memcmp(first, F, 24 * (size_t)K) ? "differ" : "the same", energy[v]);
    }
    int rounds = argc > 1 ? atoi(argv[1]) : 40;
    double *ns = malloc(sizeof(double) * 3 * rounds), sink = 0;
    for (int r = 0; r < rounds; r++)
        for (int v = 0; v < 3; v++) {
            double t = now();
            for (int i = 0; i < 20; i++) sink += passes[v]();
            ns[v * rounds + r] = (now() - t) / 20 / K * 1e9;
        }
    for (int v = 0; v < 3; v++) {
        double *x = ns + v * rounds;
        qsort(x, rounds, sizeof(double), by_value);
        printf("%s: %.1f ns [%.1f-%.1f] per node\n", names[v], x[rounds / 2], x[0], x[rounds - 1]);
    }
    return sink == 0;  /* keeps the passes from being optimised away */
}
