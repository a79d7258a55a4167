/* Round trip between two processes over TCP loopback or a Unix socket, each
 * side "computing" (spinning) SPIN_US between messages, as the coordinator
 * and a solver do: the figure is the round trip beyond the spin, so it is
 * the wake-ups and the socket path alone. BENCHMARKS.md ("Coupled cases")
 * uses it to ask what a Unix socket would save the coupled step.
 *
 *   cc -O2 -o /tmp/socket_pingpong tools/socket_pingpong.c
 *   /tmp/socket_pingpong tcp|uds [SPIN_US=2000] [ROUNDS=300] [BYTES=40000]
 */
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}
static void spin(double us) {
    double t0 = now();
    while ((now() - t0) * 1e6 < us) {
    }
}
static void put(int fd, char *buf, int n) {
    for (int s = 0; s < n;) {
        int w = write(fd, buf + s, n - s);
        if (w <= 0) exit(1);
        s += w;
    }
}
static int get(int fd, char *buf, int n) {
    for (int s = 0; s < n;) {
        int r = read(fd, buf + s, n - s);
        if (r <= 0) return 0;
        s += r;
    }
    return 1;
}
static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    if (argc < 2 || (strcmp(argv[1], "tcp") && strcmp(argv[1], "uds"))) {
        fprintf(stderr, "usage: %s tcp|uds [SPIN_US] [ROUNDS] [BYTES]\n", argv[0]);
        return 2;
    }
    int uds = !strcmp(argv[1], "uds");
    double spin_us = argc > 2 ? atof(argv[2]) : 2000;
    int n = argc > 3 ? atoi(argv[3]) : 300, bytes = argc > 4 ? atoi(argv[4]) : 40000, one = 1;
    struct sockaddr_un ua = {.sun_family = AF_UNIX};
    struct sockaddr_in ia = {.sin_family = AF_INET, .sin_port = 0, .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
    socklen_t il = sizeof ia;
    snprintf(ua.sun_path, sizeof ua.sun_path, "/tmp/socket_pingpong.%d", (int)getpid());
    int ls = socket(uds ? AF_UNIX : AF_INET, SOCK_STREAM, 0);
    if (uds ? bind(ls, (void *)&ua, sizeof ua) : bind(ls, (void *)&ia, sizeof ia)) { perror("bind"); return 1; }
    if (!uds) getsockname(ls, (void *)&ia, &il);
    listen(ls, 1);
    char *buf = calloc(bytes, 1);
    if (fork() == 0) { /* the "solver": answers after computing */
        int c = accept(ls, 0, 0);
        if (!uds) setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        while (get(c, buf, bytes)) {
            spin(spin_us);
            put(c, buf, bytes);
        }
        return 0;
    }
    int c = socket(uds ? AF_UNIX : AF_INET, SOCK_STREAM, 0);
    if (uds ? connect(c, (void *)&ua, sizeof ua) : connect(c, (void *)&ia, sizeof ia)) { perror("connect"); return 1; }
    if (!uds) setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    double *lat = malloc(n * sizeof *lat);
    for (int i = 0; i < n; i++) {
        double t0 = now();
        put(c, buf, bytes);
        get(c, buf, bytes);
        lat[i] = (now() - t0) * 1e6 - spin_us;
        spin(spin_us); /* the other solver's turn: the answering side sleeps */
    }
    close(c);
    wait(0);
    if (uds) unlink(ua.sun_path);
    qsort(lat, n, sizeof *lat, cmp);
    printf("%s, spin %.0f us, %d B each way: round trip beyond the spin, median %.1f us (p10 %.1f, p90 %.1f)\n", argv[1], spin_us, bytes,
           lat[n / 2], lat[n / 10], lat[9 * n / 10]);
    return 0;
}
