/* pool.c - the host's threads, the library's own (host/pool.c), compiled into the support
 * library too: one pool for the library, the tests and clbench. */
#include "../host/pool.c"
