/* The library's version, as osqp_version() gives OSQP's. */
#ifndef UWMP_VERSION_H
#define UWMP_VERSION_H

/* "MAJOR.MINOR.PATCH", from the VERSION file of the source tree: the same
 * string as `pkg-config --modversion uwmp` and every program's --version. */
const char *uwmp_version(void);

#endif /* UWMP_VERSION_H */
