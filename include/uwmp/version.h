/* The version of uwmp: one string, carried by planner_status_t.version
 * (protocol.md) and printed by uwmpd --version. */
#ifndef UWMP_VERSION_H
#define UWMP_VERSION_H

#define UWMP_VERSION "0.14.0"

/* UWMP_VERSION as compiled into the library (which may differ from the header a program was built with). */
const char *uwmp_version(void);

#endif /* UWMP_VERSION_H */
