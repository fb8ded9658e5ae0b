/* Stage 2 of Algorithm 1 for one hand on a transition-table world, fused into one C loop.
 *
 * The same computation as learning.reach.stage2.stage2_step restricted to one hand: the frozen MSOM
 * (eqs. 1-5 from the previous winner's merged context), the frozen generator, the behaviour
 * policy of the mode, one attempt on the table, the TD error and the actor and critic steps,
 * in the same precisions (MSOM in double, networks in float) and the same order of updates.
 * A hand's weights (about 90 kB) stay in cache for a whole call, which is what makes it fast.
 * Built and loaded by learning/fused.py; the tests hold it to the torch paths.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

typedef struct {
    /* sizes */
    int64_t n;      /* pattern size = MSOM units */
    int64_t h;      /* hidden units of actor and critic */
    int64_t gh;     /* hidden units of the generator */
    int64_t a;      /* actions */
    int64_t m;      /* input size */
    int64_t sb;     /* state bits in x */
    int64_t p1;     /* columns of the landmark-bit table: locations + 1 ("in the air") */
    int64_t epochs; /* epochs in all (row length of the histories) */
    int64_t block;  /* uniforms per refill */
    int64_t states; /* S, states of the table */
    int64_t slots;  /* hash slots of each hand's cache (a power of 2) */
    int64_t entries;/* entries each hand's cache can hold */
    /* the run */
    int64_t mode; /* 0 paper, 1 paper-literal, 2 improved */
    int64_t max_attempts;
    int64_t goal;
    int64_t start;
    double gamma;
    float lr_actor, lr_critic;
    double zeta, nu;
    /* the table, shared by all hands */
    const int64_t *next;       /* [S, A], -1 refused */
    const int64_t *slip;       /* [S, A] felt event, or NULL: the action itself */
    const double *state_bits;  /* [S, sb] */
    const int64_t *touched;    /* [S, 2], p1 - 1 in the air */
    const int64_t *location;   /* [S] */
    /* per hand, batch-major */
    const int64_t *bit;        /* [B, p1] landmark bit of each location, -1 none */
    float *aw1, *ab1, *aw2, *ab2;       /* actor  [B,n,h] [B,h] [B,h,a] [B,a] */
    float *cw1, *cb1, *cw2, *cb2;       /* critic [B,n,h] [B,h] [B,h,1] [B,1] */
    const float *gw1, *gb1, *gw2, *gb2; /* generator [B,n,gh] [B,gh] [B,gh,a] [B,a] */
    const double *msom_w, *msom_c, *merged; /* [B, n, m] */
    double *pattern;     /* [B, n] */
    float *g;            /* [B, a] */
    const float *start_g;/* [B, a] */
    int64_t *previous;   /* [B] previous winner, -1 at a sequence start */
    int64_t *epoch, *attempts, *reward; /* [B] */
    int32_t *hist_attempts, *hist_reward; /* [B, epochs] */
    int64_t *world_state; /* [B] */
    const double *ubuf;   /* [B, block] */
    int64_t *upos;        /* [B] */
    /* each hand's cache of the frozen MSOM and generator: (previous winner, state, action) ->
       entry; the frozen maps make it exact, as in learning.learners.msom.FrozenMSOM */
    int64_t *ckey;        /* [B, slots] key + 1, 0 empty */
    int64_t *cval;        /* [B, slots] entry */
    float *cpattern;      /* [B, entries, n] */
    float *cg;            /* [B, entries, a] */
    int64_t *cwinner;     /* [B, entries] */
    int64_t *ccount;      /* [B] entries used */
} Hands;

enum { MAX_N = 4096, MAX_H = 4096, MAX_A = 64, MAX_M = 4096 };

#if defined(__AVX2__)
#include <immintrin.h>
__m256 _ZGVdN8v_tanhf(__m256); /* glibc's libmvec */
static void tanh_all(float *v, int64_t k) {
    int64_t i = 0;
    for (; i + 8 <= k; i += 8) _mm256_storeu_ps(v + i, _ZGVdN8v_tanhf(_mm256_loadu_ps(v + i)));
    for (; i < k; i++) v[i] = tanhf(v[i]);
}
#else
static void tanh_all(float *v, int64_t k) {
    for (int64_t i = 0; i < k; i++) v[i] = tanhf(v[i]);
}
#endif

/* tanh hidden layer then linear output: out = b2 + tanh(b1 + x W1) W2 */
static void forward(const float *x, const float *w1, const float *b1, const float *w2, const float *b2,
                    int64_t n, int64_t h, int64_t o, float *hid, float *out) {
    for (int64_t j = 0; j < h; j++) hid[j] = 0.0f;
    for (int64_t i = 0; i < n; i++) {
        const float xi = x[i];
        const float *row = w1 + i * h;
        for (int64_t j = 0; j < h; j++) hid[j] += xi * row[j];
    }
    for (int64_t j = 0; j < h; j++) hid[j] = b1[j] + hid[j];
    tanh_all(hid, h);
    for (int64_t k = 0; k < o; k++) out[k] = 0.0f;
    for (int64_t j = 0; j < h; j++) {
        const float hj = hid[j];
        const float *row = w2 + j * o;
        for (int64_t k = 0; k < o; k++) out[k] += hj * row[k];
    }
    for (int64_t k = 0; k < o; k++) out[k] = b2[k] + out[k];
}

/* A one-output network at two inputs in one pass over W1: v(x) and v(y). */
static void forward_pair(const float *x, const float *y, const float *w1, const float *b1, const float *w2,
                         const float *b2, int64_t n, int64_t h, float *hx, float *hy, float *vx, float *vy) {
    for (int64_t j = 0; j < h; j++) hx[j] = hy[j] = 0.0f;
    for (int64_t i = 0; i < n; i++) {
        const float xi = x[i], yi = y[i];
        const float *row = w1 + i * h;
        for (int64_t j = 0; j < h; j++) {
            hx[j] += xi * row[j];
            hy[j] += yi * row[j];
        }
    }
    for (int64_t j = 0; j < h; j++) {
        hx[j] = b1[j] + hx[j];
        hy[j] = b1[j] + hy[j];
    }
    tanh_all(hx, h);
    tanh_all(hy, h);
    float sx = 0.0f, sy = 0.0f;
    for (int64_t j = 0; j < h; j++) {
        sx += hx[j] * w2[j];
        sy += hy[j] * w2[j];
    }
    *vx = b2[0] + sx;
    *vy = b2[0] + sy;
}

/* theta += lr * d_out . d out / d theta (learning.networks.BatchedMLP.ascend) */
static void ascend(const float *x, const float *hid, const float *d_out, float lr, float *w1, float *b1, float *w2,
                   float *b2, int64_t n, int64_t h, int64_t o, float *dz) {
    for (int64_t j = 0; j < h; j++) {
        float s = 0.0f;
        const float *row = w2 + j * o;
        for (int64_t k = 0; k < o; k++) s += d_out[k] * row[k];
        dz[j] = s * (1.0f - hid[j] * hid[j]);
    }
    for (int64_t j = 0; j < h; j++) {
        float *row = w2 + j * o;
        for (int64_t k = 0; k < o; k++) row[k] += lr * (hid[j] * d_out[k]);
    }
    for (int64_t k = 0; k < o; k++) b2[k] += lr * d_out[k];
    for (int64_t i = 0; i < n; i++) {
        const float xi = x[i];
        float *row = w1 + i * h;
        for (int64_t j = 0; j < h; j++) row[j] += lr * (xi * dz[j]);
    }
    for (int64_t j = 0; j < h; j++) b1[j] += lr * dz[j];
}

static void softmax(const float *z, int64_t k, float *out) {
    float mx = z[0];
    for (int64_t i = 1; i < k; i++) mx = z[i] > mx ? z[i] : mx;
    float sum = 0.0f;
    for (int64_t i = 0; i < k; i++) {
        out[i] = expf(z[i] - mx);
        sum += out[i];
    }
    for (int64_t i = 0; i < k; i++) out[i] /= sum;
}

/* The frozen MSOM (eqs. 1-5) on input x after previous winner prev: pattern and winner. */
static int64_t msom_pattern(const Hands *H, int64_t b, const double *x, int64_t prev, double *pattern) {
    const int64_t n = H->n, m = H->m;
    const double *w = H->msom_w + b * n * m, *c = H->msom_c + b * n * m;
    const double *ctx = prev >= 0 ? H->merged + (b * n + prev) * m : NULL;
    int64_t winner = 0;
    double dmin = INFINITY;
    for (int64_t i = 0; i < n; i++) {
        double dx = 0.0, dc = 0.0;
        for (int64_t k = 0; k < m; k++) {
            const double e = x[k] - w[i * m + k];
            const double f = (ctx ? ctx[k] : 0.0) - c[i * m + k];
            dx += e * e;
            dc += f * f;
        }
        const double d = (1.0 - H->zeta) * dx + H->zeta * dc;
        pattern[i] = d;
        if (d < dmin) {
            dmin = d;
            winner = i;
        }
    }
    double sum = 0.0;
    for (int64_t i = 0; i < n; i++) {
        pattern[i] = exp(-H->nu * (pattern[i] - dmin));
        sum += pattern[i];
    }
    for (int64_t i = 0; i < n; i++) pattern[i] /= sum;
    return winner;
}

/* Run hand b until its epoch reaches until_epoch (returns 0) or its uniforms run out (1). */
int64_t run_hand(const Hands *H, int64_t b, int64_t until_epoch) {
    const int64_t n = H->n, h = H->h, gh = H->gh, A = H->a, m = H->m;
    if (n > MAX_N || h > MAX_H || gh > MAX_H || A > MAX_A || m > MAX_M) return -1;
    float *aw1 = H->aw1 + b * n * h, *ab1 = H->ab1 + b * h, *aw2 = H->aw2 + b * h * A, *ab2 = H->ab2 + b * A;
    float *cw1 = H->cw1 + b * n * h, *cb1 = H->cb1 + b * h, *cw2 = H->cw2 + b * h, *cb2 = H->cb2 + b;
    const float *gw1 = H->gw1 + b * n * gh, *gb1 = H->gb1 + b * gh, *gw2 = H->gw2 + b * gh * A,
                *gb2 = H->gb2 + b * A;
    double *pattern = H->pattern + b * n;
    float *g = H->g + b * A;
    const double *ubuf = H->ubuf + b * H->block;
    const int64_t *bit = H->bit + b * H->p1;

    float s[n], s_next[n], ha[h], hc[h], hc_next[h], dz[h], gh_buf[gh];
    double x[m], following[n];
    float z[MAX_A], probs[MAX_A], pi[MAX_A], tmp[MAX_A], g_next[MAX_A], score[MAX_A], v, v_next, delta;
    double cum[MAX_A];

    while (H->epoch[b] < until_epoch) {
        if (H->upos[b] >= H->block) return 1;
        for (int64_t i = 0; i < n; i++) s[i] = (float)pattern[i];
        forward(s, aw1, ab1, aw2, ab2, n, h, A, ha, z);
        if (H->mode == 0) {
            for (int64_t k = 0; k < A; k++) tmp[k] = z[k] * g[k];
            softmax(tmp, A, probs);
        } else if (H->mode == 1) {
            softmax(z, A, tmp);
            for (int64_t k = 0; k < A; k++) tmp[k] *= g[k];
            softmax(tmp, A, probs);
        } else {
            for (int64_t k = 0; k < A; k++) tmp[k] = z[k] + logf(g[k] > 1e-12f ? g[k] : 1e-12f);
            softmax(tmp, A, probs);
        }
        /* learning.reach.stage2.sample: the first action whose cumulative probability exceeds u */
        const double u = ubuf[H->upos[b]++];
        double total = 0.0;
        for (int64_t k = 0; k < A; k++) {
            total += (double)probs[k];
            cum[k] = total;
        }
        int64_t action = 0;
        for (int64_t k = 0; k < A; k++) action += cum[k] <= u * total;
        if (action > A - 1) action = A - 1;

        /* the table world's step and input vector (haptics.worlds.table.TableWorld) */
        const int64_t state = H->world_state[b];
        const int64_t nxt = H->next[state * A + action];
        memcpy(following, pattern, n * sizeof(double));
        memcpy(g_next, g, A * sizeof(float));
        if (nxt >= 0) {
            const int64_t event = H->slip ? H->slip[state * A + action] : action;
            H->world_state[b] = nxt;
            const int64_t key = ((H->previous[b] + 1) * H->states + state) * A + action + 1;
            int64_t *keys = H->ckey + b * H->slots, *vals = H->cval + b * H->slots;
            int64_t slot = (int64_t)(((uint64_t)key * 0x9E3779B97F4A7C15ull) >> 40) & (H->slots - 1);
            while (keys[slot] != 0 && keys[slot] != key) slot = (slot + 1) & (H->slots - 1);
            if (keys[slot] == key) {
                const int64_t e = vals[slot];
                const float *cp = H->cpattern + (b * H->entries + e) * n;
                for (int64_t i = 0; i < n; i++) s_next[i] = cp[i];
                memcpy(g_next, H->cg + (b * H->entries + e) * A, A * sizeof(float));
                H->previous[b] = H->cwinner[b * H->entries + e];
            } else {
                for (int64_t k = 0; k < m; k++) x[k] = 0.0;
                if (event >= 0) x[event] = 1.0;
                for (int64_t k = 0; k < H->sb; k++) x[A + k] = H->state_bits[nxt * H->sb + k];
                for (int64_t seg = 0; seg < 2; seg++) {
                    const int64_t lb = bit[H->touched[nxt * 2 + seg]];
                    if (lb >= 0) x[A + H->sb + lb] = 1.0;
                }
                const int64_t winner = msom_pattern(H, b, x, H->previous[b], following);
                for (int64_t i = 0; i < n; i++) s_next[i] = (float)following[i];
                forward(s_next, gw1, gb1, gw2, gb2, n, gh, A, gh_buf, g_next);
                for (int64_t k = 0; k < A; k++) g_next[k] = 1.0f / (1.0f + expf(-g_next[k]));
                H->previous[b] = winner;
                const int64_t e = H->ccount[b];
                /* a full cache, or one slot short of a full table, just stops remembering */
                if (e < H->entries && 2 * e < H->slots) {
                    keys[slot] = key;
                    vals[slot] = e;
                    memcpy(H->cpattern + (b * H->entries + e) * n, s_next, n * sizeof(float));
                    memcpy(H->cg + (b * H->entries + e) * A, g_next, A * sizeof(float));
                    H->cwinner[b * H->entries + e] = winner;
                    H->ccount[b] = e + 1;
                }
            }
            for (int64_t i = 0; i < n; i++) following[i] = (double)s_next[i];
        } else {
            memcpy(s_next, s, n * sizeof(float));
        }
        const int at_goal = H->location[H->world_state[b]] == H->goal;
        const float r = at_goal ? 1.0f : -1.0f;

        forward_pair(s, s_next, cw1, cb1, cw2, cb2, n, h, hc, hc_next, &v, &v_next);
        delta = at_goal ? r - v : r + (float)H->gamma * v_next - v;
        ascend(s, hc, &delta, H->lr_critic, cw1, cb1, cw2, cb2, n, h, 1, dz);
        if (H->mode == 2) {
            memcpy(pi, probs, A * sizeof(float));
        } else {
            softmax(z, A, pi);
        }
        for (int64_t k = 0; k < A; k++) score[k] = delta * ((k == action ? 1.0f : 0.0f) - pi[k]);
        ascend(s, ha, score, H->lr_actor, aw1, ab1, aw2, ab2, n, h, A, dz);

        memcpy(pattern, following, n * sizeof(double));
        memcpy(g, g_next, A * sizeof(float));
        H->attempts[b] += 1;
        H->reward[b] += at_goal ? 1 : -1;
        if (at_goal || H->attempts[b] >= H->max_attempts) {
            const int64_t e = H->epoch[b];
            H->hist_attempts[b * H->epochs + e] = (int32_t)H->attempts[b];
            H->hist_reward[b * H->epochs + e] = (int32_t)H->reward[b];
            H->epoch[b] = e + 1;
            H->attempts[b] = 0;
            H->reward[b] = 0;
            for (int64_t i = 0; i < n; i++) pattern[i] = 1.0 / (double)n;
            H->previous[b] = -1;
            H->world_state[b] = H->start;
            memcpy(g, H->start_g + b * A, A * sizeof(float));
        }
    }
    return 0;
}
