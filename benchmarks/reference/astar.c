/* The compiled grid A* of kernels/gridsearch.py written in plain C, as a ceiling for the kernel:
 * `benchmarks/mnhs.py` builds it with the system's C compiler (-O2) and times it beside the kernel.
 *
 * The same search: a binary heap of entries (f, -g, seq, node) with lazy deletion, the padded grid's
 * 8 moves (a diagonal with both sides free), float64 costs, the Euclidean heuristic. It expands the
 * same nodes in the same order as the kernel and the Python loop.
 */
#include <math.h>
#include <stdint.h>

typedef struct {
    double f, minus_g;
    int32_t seq, node;
} Entry;

static int before(const Entry *a, const Entry *b) {
    if (a->f != b->f) return a->f < b->f;
    if (a->minus_g != b->minus_g) return a->minus_g < b->minus_g;
    return a->seq < b->seq;
}

/* A* from node `source` to `target` of `cells` (1 = free, a blocked border), rows `stride` long.
 * Returns the nodes expanded and sets *cost (INFINITY when there is no path), or -1 when the heap's
 * `capacity` entries are too few. `g`, `parent` and `closed` are `size` long, scratch. */
long grid_astar(const uint8_t *cells, int32_t size, int32_t stride, int32_t source, int32_t target,
                double *cost, double *g, int32_t *parent, uint8_t *closed, Entry *heap, long capacity) {
    const int32_t offset[8] = {1, -1, stride, -stride, stride + 1, -stride + 1, stride - 1, -stride - 1};
    const int32_t side_x[8] = {0, 0, 0, 0, 1, 1, -1, -1};
    const int32_t side_y[8] = {0, 0, 0, 0, stride, -stride, stride, -stride};
    const double step[8] = {1, 1, 1, 1, M_SQRT2, M_SQRT2, M_SQRT2, M_SQRT2};
    const int32_t goal_x = target % stride, goal_y = target / stride;
    const int32_t start_x = source % stride - goal_x, start_y = source / stride - goal_y;
    for (int32_t i = 0; i < size; i++) {
        g[i] = INFINITY;
        closed[i] = 0;
    }
    long count = 1, expanded = 0;
    int32_t seq = 1;
    g[source] = 0.0;
    heap[0] = (Entry){sqrt((double)(start_x * start_x + start_y * start_y)), -0.0, 0, source};
    *cost = INFINITY;
    while (count > 0) {
        Entry top = heap[0];
        if (--count > 0) {   /* the last entry sifts down from the root */
            Entry last = heap[count];
            long at = 0;
            for (;;) {
                long child = 2 * at + 1;
                if (child >= count) break;
                if (child + 1 < count && before(&heap[child + 1], &heap[child])) child++;
                if (!before(&heap[child], &last)) break;
                heap[at] = heap[child];
                at = child;
            }
            heap[at] = last;
        }
        int32_t node = top.node;
        double g_node = -top.minus_g;
        if (g_node != g[node] || closed[node]) continue;   /* stale */
        if (node == target) {
            *cost = g_node;
            return expanded;
        }
        closed[node] = 1;
        expanded++;
        for (int m = 0; m < 8; m++) {
            int32_t next = node + offset[m];
            if (!cells[next] || (side_x[m] && !(cells[node + side_x[m]] && cells[node + side_y[m]]))) continue;
            double g_new = g_node + step[m];
            if (g_new >= g[next]) continue;
            if (count == capacity) return -1;
            g[next] = g_new;
            parent[next] = node;
            closed[next] = 0;
            int32_t dx = next % stride - goal_x, dy = next / stride - goal_y;
            Entry entry = {g_new + sqrt((double)(dx * dx + dy * dy)), -g_new, seq++, next};
            long at = count++;   /* the new entry sifts up */
            while (at > 0 && before(&entry, &heap[(at - 1) / 2])) {
                heap[at] = heap[(at - 1) / 2];
                at = (at - 1) / 2;
            }
            heap[at] = entry;
        }
    }
    return expanded;
}
