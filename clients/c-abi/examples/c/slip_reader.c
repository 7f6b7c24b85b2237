/* Reads slip states from a running glance through the C API.
 *
 *   slip_reader [PREFIX [N]]
 *
 * Attaches to the glance instance with service prefix PREFIX (default "glance"), waits for
 * N slip states (default 300) and prints one line per state:
 *
 *   <seq> <margin> <status flags, hexadecimal>
 *
 * then a summary line on stderr. Exit status: 0 if N states with consecutive sequence
 * numbers arrived, 1 if states were missed (sequence gaps) or stopped arriving, 2 on a usage
 * or API error.
 *
 * Build (from the glance-c crate, after `cargo build`):
 *   cc examples/c/slip_reader.c -Iinclude -L<target>/debug -lglance_c \
 *      -Wl,-rpath,<target>/debug -o slip_reader
 */

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>

#include "glance.h"

/* How long to wait for the first state (the daemon may still be starting) and for each
 * following one (the slip loop runs at 650 Hz, so one period is about 1.5 ms). */
#define FIRST_TIMEOUT_MS 10000u
#define NEXT_TIMEOUT_MS 1000u

static int parse_count(const char *s, unsigned long *out) {
    char *end = NULL;
    errno = 0;
    unsigned long v = strtoul(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v == 0) {
        return -1;
    }
    *out = v;
    return 0;
}

int main(int argc, char **argv) {
    const char *prefix = argc > 1 ? argv[1] : "glance";
    unsigned long n = 300;
    if (argc > 3 || (argc == 3 && parse_count(argv[2], &n) != 0)) {
        fprintf(stderr, "usage: %s [PREFIX [N]]  (N > 0, default 300)\n", argv[0]);
        return 2;
    }
    if (glance_schema_version() != GLANCE_SCHEMA_VERSION) {
        fprintf(stderr, "glance.h is for wire version %u, libglance_c reads %u\n",
                (unsigned)GLANCE_SCHEMA_VERSION, (unsigned)glance_schema_version());
        return 2;
    }

    GlanceError err = GLANCE_ERROR_OK;
    GlanceSlipSubscriber *sub = glance_slip_subscriber_new(prefix, &err);
    if (sub == NULL) {
        fprintf(stderr, "attach to '%s': %s (%s)\n", prefix, glance_error_message(err),
                glance_last_error_message());
        return 2;
    }
    fprintf(stderr, "libglance_c %s: reading %lu slip states from %s/slip/state\n",
            glance_version(), n, prefix);

    unsigned long received = 0;
    unsigned long gaps = 0;
    uint64_t missed = 0;
    uint64_t last_seq = 0;
    int status = 0;
    while (received < n) {
        GlanceSlipState s;
        uint32_t timeout = received == 0 ? FIRST_TIMEOUT_MS : NEXT_TIMEOUT_MS;
        int32_t rc = glance_slip_subscriber_wait(sub, timeout, &s);
        if (rc < 0) {
            fprintf(stderr, "wait: %s (%s)\n", glance_error_message(rc),
                    glance_last_error_message());
            status = 2;
            break;
        }
        if (rc == 0) {
            fprintf(stderr, "no slip state within %" PRIu32 " ms after %lu states\n", timeout,
                    received);
            status = 1;
            break;
        }
        if (received > 0 && s.header.seq != last_seq + 1) {
            gaps += 1;
            missed += s.header.seq > last_seq ? s.header.seq - last_seq - 1 : 0;
            fprintf(stderr, "gap: seq %" PRIu64 " after %" PRIu64 "\n", s.header.seq, last_seq);
        }
        last_seq = s.header.seq;
        received += 1;
        printf("%" PRIu64 " %.6f 0x%02" PRIx32 "\n", s.header.seq, s.margin, s.status);
    }
    glance_slip_subscriber_free(sub);

    if (fflush(stdout) != 0) {
        perror("stdout");
        return 2;
    }
    fprintf(stderr, "received %lu of %lu states, %lu gaps (%" PRIu64 " missed)\n", received, n,
            gaps, missed);
    if (status != 0) {
        return status;
    }
    return gaps == 0 ? 0 : 1;
}
