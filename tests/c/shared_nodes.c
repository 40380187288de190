// Nodes for the suites that need a whole node (node, node_period, owntime). A node holds the mission
// state (~300 kB) and its solver's KLU objects in the runner's shared SuiteSparse arena, which never
// frees: the suites share two nodes carved once, and re-initialising a node releases its solver.
#include <string.h>

#include "gnc/arena.h"
#include "gnc/gnc_assert.h"
#include "gnc/node.h"

arena_t *test_shared_arena(void);          // test_arena.c
gnc_node_t *test_shared_node(unsigned i);  // i = 0 or 1

#define SHARED_NODES 2U
static gnc_node_t *nodes[SHARED_NODES];

gnc_node_t *test_shared_node(unsigned i)
{
    GNC_ASSERT(i < SHARED_NODES);
    if (nodes[i] == NULL) {
        nodes[i] = (gnc_node_t *)gnc_arena_alloc(test_shared_arena(), sizeof(gnc_node_t));
        GNC_ASSERT(nodes[i] != NULL);
        memset(nodes[i], 0, sizeof *nodes[i]);
    }
    return nodes[i];
}
