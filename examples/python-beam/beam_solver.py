#!/usr/bin/env python3
"""A cosim solid solver written from proto/cosim.proto alone: a linear
Euler-Bernoulli cantilever (Hermite elements, Newmark's average
acceleration), served as cosim.v1.SolidSolver.

It is two-dimensional (its Describe lists the dimensions [2], so cosim
refuses a 3-D case on it). It takes one rectangular body clamped at one
end of its long axis, and
shows every duty of a solid solver: the health service, the LISTENING line,
the run's token, the stdin watch, Describe, Configure with its refusals,
Advance (unary and streamed), the coupling particles' kinematics with the
interface's normals and segments, probes, Snapshot, Shutdown.
docs/writing-a-solver.md walks through it.

    python3 beam_solver.py --port 0    # prints LISTENING 127.0.0.1:PORT
"""

import argparse
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import threading
from concurrent import futures

import grpc
import numpy as np
from grpc_health.v1 import health, health_pb2, health_pb2_grpc

HERE = pathlib.Path(__file__).resolve().parent
PROTO_DIR = HERE.parent.parent / "proto"


def load_contract():
    """Generates the Python messages and stubs of cosim.proto (grpc_tools)
    into a temporary directory and imports them."""
    out = tempfile.mkdtemp(prefix="cosim-proto-")
    subprocess.run(
        [sys.executable, "-m", "grpc_tools.protoc", f"-I{PROTO_DIR}", f"--python_out={out}", f"--grpc_python_out={out}", "cosim.proto"],
        check=True,
    )
    sys.path.insert(0, out)
    import cosim_pb2
    import cosim_pb2_grpc

    return cosim_pb2, cosim_pb2_grpc


pb, pb_grpc = load_contract()
SERVICE = "cosim.v1.SolidSolver"


class Refused(Exception):
    """A request the solver refuses: gRPC status `code` and the reason."""

    def __init__(self, code, message):
        super().__init__(message)
        self.code = code


def bad(message):
    return Refused(grpc.StatusCode.INVALID_ARGUMENT, message)


def cells_across(length, dp):
    """The contract's lattice rule: r = round(L / dp) half away from zero,
    less one where r dp overhangs L by more than dp / 4."""
    r = math.floor(length / dp + 0.5)
    return r - 1 if r * dp > length + 0.25 * dp else r


def hermite(xi, le):
    """Cubic Hermite shape functions on an element of length le at xi in
    [0, 1]: values and first and second derivatives for (w0, t0, w1, t1)."""
    n = np.array([1 - 3 * xi**2 + 2 * xi**3, le * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3, le * (-(xi**2) + xi**3)])
    d1 = np.array([-6 * xi + 6 * xi**2, le * (1 - 4 * xi + 3 * xi**2), 6 * xi - 6 * xi**2, le * (-2 * xi + 3 * xi**2)]) / le
    d2 = np.array([-6 + 12 * xi, le * (-4 + 6 * xi), 6 - 12 * xi, le * (-2 + 6 * xi)]) / le**2
    return n, d1, d2


class Beam:
    """The cantilever: its particles on the contract's lattice, its beam
    model along the body's long axis, and its state."""

    def __init__(self, cfg):
        if cfg.contract_version // 100 != pb.CONTRACT_VERSION_CURRENT // 100:
            raise Refused(grpc.StatusCode.FAILED_PRECONDITION, f"contract version {cfg.contract_version} not spoken (this solver speaks {pb.CONTRACT_VERSION_CURRENT})")
        if not (cfg.dp > 0 and math.isfinite(cfg.dp)):
            raise bad(f"dp must be positive and finite, got {cfg.dp}")
        if len(cfg.bodies) != 1:
            raise bad(f"bodies: the beam solver takes one body, got {len(cfg.bodies)}")
        body = cfg.bodies[0]
        if body.HasField("shape"):
            raise bad("bodies[0].shape: the beam solver takes a rectangle")
        m = body.material
        if not (m.rho0 > 0 and m.youngs_modulus > 0 and -1 < m.poisson_ratio < 0.5):
            raise bad("bodies[0].material: rho0 > 0, youngs_modulus > 0 and poisson_ratio in (-1, 0.5) needed")
        if len(cfg.clamps) != 1 or cfg.clamps[0].HasField("shape"):
            raise bad("clamps: the beam solver takes one rectangular clamp at one end of the body")
        if cfg.loads or cfg.HasField("initial_velocity") or cfg.damping != 0 or cfg.interface_corners:
            raise bad("loads, initial_velocity, damping, interface_corners: not taken (Describe does not list them)")
        if not cfg.HasField("domain"):
            raise bad("domain missing")
        gx, gy = cfg.gravity_x, cfg.gravity_y
        if not (math.isfinite(gx) and math.isfinite(gy)):
            raise bad("gravity_x, gravity_y must be finite")
        r, c, dp = body.rect, cfg.clamps[0].region, cfg.dp
        if not (r.x1 > r.x0 and r.y1 > r.y0):
            raise bad("bodies[0].rect is empty")
        self.cfg, self.dp = cfg, dp
        self.rect = (r.x0, r.y0, r.x1, r.y1)
        nx, ny = cells_across(r.x1 - r.x0, dp), cells_across(r.y1 - r.y0, dp)
        if nx < 1 or ny < 1:
            raise bad(f"bodies[0].rect holds no particle at dp = {dp}")
        self.nx, self.ny = nx, ny
        # Particles row by row from the lower left, as the contract numbers them.
        ii, jj = np.meshgrid(np.arange(nx), np.arange(ny))
        self.X = np.stack([r.x0 + (ii.ravel() + 0.5) * dp, r.y0 + (jj.ravel() + 0.5) * dp], axis=1)
        inside = lambda p: c.x0 <= p[0] <= c.x1 and c.y0 <= p[1] <= c.y1  # noqa: E731
        self.clamped = np.array([inside(p) for p in self.X])
        if not self.clamped.any():
            raise bad("clamps[0] holds no particle")
        # The beam's axis: along the longer side, from the clamped end (s = 0 at the clamp's face).
        horizontal = (r.x1 - r.x0) >= (r.y1 - r.y0)
        e_s = np.array([1.0, 0.0]) if horizontal else np.array([0.0, 1.0])
        s_all = self.X @ e_s
        if s_all[self.clamped].mean() > s_all.mean():
            e_s = -e_s
            s_all = -s_all
        self.e_s, self.e_t = e_s, np.array([-e_s[1], e_s[0]])
        free_s = s_all[~self.clamped]
        if free_s.size == 0:
            raise bad("clamps[0] holds the whole body")
        self.s_root = 0.5 * (s_all[self.clamped].max() + free_s.min())
        if (s_all[self.clamped] > free_s.min()).any():
            raise bad("clamps[0] must hold one end of the body's long axis, across its whole depth")
        far = max(np.array([r.x0, r.x1]) * e_s[0]) if horizontal else max(np.array([r.y0, r.y1]) * e_s[1])
        self.length = far - self.s_root
        axis_mid = 0.5 * (r.y0 + r.y1) if horizontal else 0.5 * (r.x0 + r.x1)
        depth = (r.y1 - r.y0) if horizontal else (r.x1 - r.x0)
        self.s = s_all - self.s_root
        # Transverse offset from the axis (the body's mid-line).
        self.t_axis = axis_mid * (self.e_t[1] if horizontal else self.e_t[0])
        self.t = self.X @ self.e_t - self.t_axis
        e_mod = m.youngs_modulus / (1 - m.poisson_ratio**2) if body.plane_strain else m.youngs_modulus
        self.ei, self.rho_a, self.depth = e_mod * depth**3 / 12.0, m.rho0 * depth, depth
        self.youngs, self.rho0 = m.youngs_modulus, m.rho0
        self.mass_p = m.rho0 * dp * dp
        self.assemble(max(4, int(round(self.length / dp))))
        # The weight's transverse component as consistent nodal loads.
        self.f_gravity = self.rho_a * (np.array([gx, gy]) @ self.e_t) * self.uniform_load
        self.u = np.zeros(self.ndof)
        self.v = np.zeros(self.ndof)
        self.a = np.linalg.solve(self.M, self.f_gravity)
        self.f_fluid = np.zeros(self.ndof)
        self.fluid = np.zeros((len(self.X), 2))
        self.time, self.step, self.blown_up, self.dt_factored = 0.0, 0, None, None
        # Per particle, the rows that take the dofs to w, w' and w'' there (zero in the clamp).
        self.W = np.zeros((3, len(self.X), self.ndof))
        for p, si in enumerate(self.s):
            it = self.interpolant(si)
            if it is not None:
                for d in range(3):
                    self.W[d, p, it[0]] = it[1 + d]
        self.coupling = self.coupling_set(cfg.coupling_reach)
        self.chains = self.interface_chains()
        self.probes = list(cfg.probes)
        for k, p in enumerate(self.probes):
            if p.kind not in DESCRIPTION.probe_kinds:
                raise bad(f"probes[{k}].kind {pb.ProbeKind.Name(p.kind)} is not answered by this solver")

    def assemble(self, n_el):
        """Stiffness and consistent mass of n_el Hermite elements, the root's two dofs removed."""
        le = self.length / n_el
        k = self.ei / le**3 * np.array([[12, 6 * le, -12, 6 * le], [6 * le, 4 * le**2, -6 * le, 2 * le**2], [-12, -6 * le, 12, -6 * le], [6 * le, 2 * le**2, -6 * le, 4 * le**2]])
        m = self.rho_a * le / 420 * np.array([[156, 22 * le, 54, -13 * le], [22 * le, 4 * le**2, 13 * le, -3 * le**2], [54, 13 * le, 156, -22 * le], [-13 * le, -3 * le**2, -22 * le, 4 * le**2]])
        q = le * np.array([0.5, le / 12, 0.5, -le / 12])
        n = 2 * (n_el + 1)
        K, M, F = np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
        for e in range(n_el):
            d = slice(2 * e, 2 * e + 4)
            K[d, d] += k
            M[d, d] += m
            F[d] += q
        self.n_el, self.le = n_el, le
        self.K, self.M, self.uniform_load = K[2:, 2:], M[2:, 2:], F[2:]
        self.ndof = n - 2
        # The first mode's period, for the step the solver asks for.
        w2 = np.linalg.eigvals(np.linalg.solve(self.M, self.K)).real
        self.period = 2 * math.pi / math.sqrt(max(w2.min(), 1e-300))

    def interpolant(self, s):
        """(dofs, N, N', N'') at axial position s (None in the clamp)."""
        if s <= 0:
            return None
        e = min(int(s / self.le), self.n_el - 1)
        xi = min(s / self.le - e, 1.0)
        n, d1, d2 = hermite(xi, self.le)
        dofs = np.arange(2 * e, 2 * e + 4) - 2
        keep = dofs >= 0
        return dofs[keep], n[keep], d1[keep], d2[keep]

    def motion(self, q):
        """Every particle's displacement-like vector for the dof vector q
        (u, v or a): w e_t - t w' e_s, linear Euler-Bernoulli kinematics."""
        w, dw = self.W[0] @ q, self.W[1] @ q
        return np.outer(w, self.e_t) - np.outer(self.t * dw, self.e_s)

    def coupling_set(self, reach):
        if reach <= 0:
            return []
        x0, y0, x1, y1 = self.rect
        d = np.minimum.reduce([self.X[:, 0] - x0, x1 - self.X[:, 0], self.X[:, 1] - y0, y1 - self.X[:, 1]])
        return [int(i) for i in np.nonzero(d < reach)[0]]

    def interface_chains(self):
        """The outer layer counter-clockwise (bottom, right, top, left),
        split at clamped particles into open chains; corners marked."""
        nx, ny = self.nx, self.ny
        pid = lambda i, j: j * nx + i  # noqa: E731
        ring = [pid(i, 0) for i in range(nx)] + [pid(nx - 1, j) for j in range(1, ny)]
        if ny > 1:
            ring += [pid(i, ny - 1) for i in range(nx - 2, -1, -1)]
        if nx > 1:
            ring += [pid(0, j) for j in range(ny - 2, 0, -1)]
        corners = {pid(0, 0), pid(nx - 1, 0), pid(nx - 1, ny - 1), pid(0, ny - 1)}
        free = [not self.clamped[p] for p in ring]
        if all(free):
            return [(ring, True, corners)]
        m = len(ring)
        s0 = free.index(False)
        chains, cur = [], []
        for d in range(1, m + 1):
            k = (s0 + d) % m
            if free[k]:
                cur.append(ring[k])
            elif cur:
                chains.append((cur, False, corners))
                cur = []
        if cur:
            chains.append((cur, False, corners))
        return chains

    def positions(self):
        return self.X + self.motion(self.u)

    def kinematics(self):
        x = self.positions()
        c = self.coupling
        v, a = self.motion(self.v)[c], self.motion(self.a)[c]
        k = pb.SolidKinematics(x=x[c, 0], y=x[c, 1], vx=v[:, 0], vy=v[:, 1], volume=[self.dp * self.dp] * len(c))
        if not self.cfg.omit_acceleration:
            k.ax.extend(a[:, 0])
            k.ay.extend(a[:, 1])
        index = {p: n for n, p in enumerate(c)}
        for nodes, closed, corners in self.chains:
            n = len(nodes)
            for j, p in enumerate(nodes):
                if p in corners or p not in index:
                    continue
                xp = x[nodes[j - 1]] if (j > 0 or closed) else None
                xn = x[nodes[(j + 1) % n]] if (j + 1 < n or closed) else None
                xk = x[p]
                xp = xp if xp is not None else (xk - (xn - xk) if xn is not None else xk)
                xn = xn if xn is not None else xk + (xk - xp)
                chord = xn - xp
                length = math.hypot(*chord)
                normal = np.array([chord[1], -chord[0]]) / length if length > 0 else np.zeros(2)
                k.interface_index.append(index[p])
                k.normal_x.append(normal[0])
                k.normal_y.append(normal[1])
                k.segment_length.append(0.5 * math.hypot(*(xk - xp)) + 0.5 * math.hypot(*(xn - xk)))
        return k

    def set_loads(self, loads):
        n = len(self.coupling)
        for name in ("pressure", "force_x", "force_y"):
            got = len(getattr(loads, name))
            if got != n:
                raise bad(f"FluidLoads.{name} has {got} entries, expected {n} (coupling particles)")
        for name in ("force_x", "force_y"):
            values = np.array(getattr(loads, name), dtype=float)
            if not np.isfinite(values).all():
                raise bad(f"FluidLoads.{name}[{int(np.argmin(np.isfinite(values)))}] is not finite")
        f = np.stack([np.array(loads.force_x, dtype=float), np.array(loads.force_y, dtype=float)], axis=1) if n else np.zeros((0, 2))
        self.fluid[:] = 0.0
        if n:
            self.fluid[self.coupling] = f
        self.fluid[self.clamped] = 0.0
        # Virtual work of each force on its particle's motion w e_t - t w' e_s.
        ft, fs = self.fluid @ self.e_t, self.fluid @ self.e_s
        self.f_fluid = self.W[0].T @ ft - self.W[1].T @ (fs * self.t)

    def stable_dt(self):
        # Implicit: any step is stable; this is the step that resolves the first mode.
        return self.period / 40.0

    def advance(self, t, dt, loads):
        if not (math.isfinite(t) and math.isfinite(dt) and dt > 0):
            raise bad(f"t = {t} and dt = {dt} must be finite with dt > 0")
        if abs(t - self.time) > 1e-9 * (1 + abs(t)):
            raise bad(f"t = {t} does not match the solver's time {self.time}")
        if self.blown_up is not None:
            raise bad(f"solver stopped after a blow-up: {self.blown_up.reason}")
        if loads is not None and (len(loads.force_x) or self.coupling):
            self.set_loads(loads)
        beta, gamma = 0.25, 0.5
        if self.dt_factored != dt:
            self.lhs = np.linalg.inv(self.M + beta * dt * dt * self.K)
            self.dt_factored = dt
        f = self.f_gravity + self.f_fluid
        u_pred = self.u + dt * self.v + (0.5 - beta) * dt * dt * self.a
        a = self.lhs @ (f - self.K @ u_pred)
        self.v = self.v + dt * ((1 - gamma) * self.a + gamma * a)
        self.u, self.a = u_pred + beta * dt * dt * a, a
        self.time, self.step = t + dt, self.step + 1
        stats = self.stats()
        if not (np.isfinite(self.u).all() and np.isfinite(self.v).all()):
            self.blown_up = pb.BlowUp(step=self.step, time=self.time, particle=0, reason="beam state not finite")
            stats.blow_up.CopyFrom(self.blown_up)
        return self.kinematics(), stats

    def stats(self):
        vs = self.motion(self.v)
        return pb.StepStats(
            substeps=1,
            v_max=float(np.sqrt((vs**2).sum(axis=1)).max()),
            kinetic_energy=float(0.5 * self.v @ self.M @ self.v),
            strain_energy=float(0.5 * self.u @ self.K @ self.u),
            momentum_x=float(self.mass_p * vs[:, 0].sum()),
            momentum_y=float(self.mass_p * vs[:, 1].sum()),
            mass=float(self.mass_p * len(self.X)),
        )

    def probe(self, pr):
        if pr.kind in (pb.PROBE_DISPLACEMENT_X, pb.PROBE_DISPLACEMENT_Y):
            if pr.interpolate:
                # A material point: the beam's field at its axial position and offset.
                point = np.array([pr.x, pr.y])
                it = self.interpolant(point @ self.e_s - self.s_root)
                t = point @ self.e_t - self.t_axis
                u = np.zeros(2) if it is None else float(self.u[it[0]] @ it[1]) * self.e_t - t * float(self.u[it[0]] @ it[2]) * self.e_s
            else:
                p = int(np.argmin(((self.X - [pr.x, pr.y]) ** 2).sum(axis=1)))
                u = self.motion(self.u)[p]
            return float(u[0] if pr.kind == pb.PROBE_DISPLACEMENT_X else u[1])
        total = self.fluid.sum(axis=0)
        if pr.kind == pb.PROBE_FLUID_FORCE_X:
            return float(total[0])
        if pr.kind == pb.PROBE_FLUID_FORCE_Y:
            return float(total[1])
        if pr.kind == pb.PROBE_FLUID_MOMENT:
            r = self.positions() - [pr.x, pr.y]
            return float((r[:, 0] * self.fluid[:, 1] - r[:, 1] * self.fluid[:, 0]).sum())
        return float("nan")

    def probe_values(self):
        return [self.probe(p) for p in self.probes]

    def snapshot(self, particles):
        s = pb.SolidSnapshot(t=self.time, probe_values=self.probe_values())
        if particles:
            u, v = self.motion(self.u), self.motion(self.v)
            # Bending stress along the axis, sigma_ss = -E t w''.
            sig = -self.youngs * self.t * (self.W[2] @ self.u)
            s.x.extend(self.X[:, 0] + u[:, 0])
            s.y.extend(self.X[:, 1] + u[:, 1])
            s.ux.extend(u[:, 0])
            s.uy.extend(u[:, 1])
            s.vx.extend(v[:, 0])
            s.vy.extend(v[:, 1])
            s.sigma_yy.extend(sig * self.e_s[1] ** 2)
            s.von_mises.extend(np.abs(sig))
            s.clamped.extend(self.clamped.astype(int))
        return s


DESCRIPTION = pb.SolidDescription(
    name="python-beam",
    version="1.0",
    method="linear Euler-Bernoulli cantilever, Hermite elements, Newmark average acceleration",
    options=["interpolate", "omit_acceleration"],
    probe_kinds=[pb.PROBE_DISPLACEMENT_X, pb.PROBE_DISPLACEMENT_Y, pb.PROBE_FLUID_FORCE_X, pb.PROBE_FLUID_FORCE_Y, pb.PROBE_FLUID_MOMENT],
    # Each of the three laws is Hooke's law at the small strains a linear beam is for.
    stress_models=[pb.STRESS_MODEL_PAPER_HOOKE_ALMANSI, pb.STRESS_MODEL_ST_VENANT_KIRCHHOFF, pb.STRESS_MODEL_NEO_HOOKEAN],
    plane_stress=True,
    plane_strain=True,
    # A beam in the plane: 2-D only (3.0), so a 3-D case is refused on it.
    dimensions=[2],
)


class Service(pb_grpc.SolidSolverServicer):
    def __init__(self, stop):
        self.beam, self.lock, self.stop = None, threading.Lock(), stop

    def guarded(self, context, fn):
        """Runs fn under the lock; a Refused becomes its status."""
        with self.lock:
            try:
                return fn()
            except Refused as e:
                context.abort(e.code, str(e))

    def configured(self):
        if self.beam is None:
            raise Refused(grpc.StatusCode.FAILED_PRECONDITION, "Configure first")
        return self.beam

    def Describe(self, request, context):
        return DESCRIPTION

    def Configure(self, request, context):
        def go():
            self.beam = Beam(request)
            b = self.beam
            return pb.SolidConfigureResponse(
                solid_particles=len(b.X),
                clamped_particles=int(b.clamped.sum()),
                stable_dt=b.stable_dt(),
                sound_speed=math.sqrt(b.youngs / b.rho0),
                coupling=b.kinematics(),
                coupling_particle_index=b.coupling,
            )

        return self.guarded(context, go)

    def step(self, request):
        b = self.configured()
        kin, stats = b.advance(request.t, request.dt, request.loads if request.HasField("loads") else None)
        resp = pb.SolidAdvanceResponse(kinematics=kin, stable_dt=b.stable_dt(), stats=stats)
        if request.probes:
            resp.probes.values.extend(b.probe_values())
        return resp

    def Advance(self, request, context):
        return self.guarded(context, lambda: self.step(request))

    def AdvanceStream(self, request_iterator, context):
        for request in request_iterator:
            yield self.guarded(context, lambda: self.step(request))

    def Snapshot(self, request, context):
        return self.guarded(context, lambda: self.configured().snapshot(request.particles))

    def Shutdown(self, request, context):
        self.stop.set()
        return pb.ShutdownResponse()


class RequireToken(grpc.ServerInterceptor):
    """With COSIM_TOKEN set, every call (health included) must carry
    `authorization: Bearer <token>`."""

    def __init__(self, token):
        self.expected = f"Bearer {token}"

        def deny(request, context):
            context.abort(grpc.StatusCode.UNAUTHENTICATED, "missing or wrong authorization token")

        self.denied = grpc.unary_unary_rpc_method_handler(deny)

    def intercept_service(self, continuation, details):
        if dict(details.invocation_metadata).get("authorization") == self.expected:
            return continuation(details)
        return self.denied


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, default=0)
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--watch-stdin", action="store_true", help="exit when standard input closes (the launching coordinator died)")
    args = ap.parse_args()
    token = os.environ.get("COSIM_TOKEN")
    stop = threading.Event()
    server = grpc.server(futures.ThreadPoolExecutor(max_workers=4), interceptors=[RequireToken(token)] if token else [], options=[("grpc.max_receive_message_length", 512 << 20), ("grpc.max_send_message_length", 512 << 20)])
    pb_grpc.add_SolidSolverServicer_to_server(Service(stop), server)
    health_servicer = health.HealthServicer()
    health_servicer.set(SERVICE, health_pb2.HealthCheckResponse.SERVING)
    health_pb2_grpc.add_HealthServicer_to_server(health_servicer, server)
    port = server.add_insecure_port(f"{args.host}:{args.port}")
    server.start()
    print(f"LISTENING {args.host}:{port}", flush=True)
    if args.watch_stdin:
        threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
    stop.wait()
    server.stop(grace=1).wait()


if __name__ == "__main__":
    main()
