#!/usr/bin/env python3
"""Continuum references for the solid cases by the finite element method.

Beam theory (Euler-Bernoulli, Timoshenko) leaves out what a 2-D elastic body
clamped into a rigid wall does at its root: the wall holds the whole end face,
and the root section warps and rotates a little. TLSPH converges to the 2-D
continuum, so that is what its discretisation error should be measured
against. This script solves the same 2-D linear elasticity problems with
biquadratic (Q9) elements, 3 x 3 Gauss points, refined until the figures stop
moving, and prints them:

  cantilever   L = 0.1, H = 0.01, plane stress, nu = 0.3, clamped face x = 0,
               parabolic shear load on the free end: tip deflection at (L, 0)
               over P L^3 / (3 E I)  (tests/cantilever.rs).
  plate        L = 0.2, H = 0.02, plane strain, nu = 0.3975 (paper 5.2),
               clamped face x = 0: first bending period t c0 / L,
               c0 = sqrt(K / rho0)  (tests/oscillating_plate.rs).
  sag          L = 0.2, t = 0.015, plane strain, nu = 0, both ends clamped,
               own weight: mid-span sag over the Timoshenko beam's
               (tests/clamped_plate.rs).
  root_step    paper 5.5's obstacle alone (0.012 x 0.08, plane strain,
               nu = 0, E = 1 MPa, rho 2500, clamped on its bottom face), 300 N/m
               applied at once at t = 0 on the lower 12 mm of its left face
               (cases/elastic_obstacle_root_load.toml): the top right corner's
               u_x over 0.04 s, by Newmark's average acceleration (no numerical
               damping); prints its extremes and writes the finest run's curve
               to cases/reference/fe_q9_obstacle_root_step_ux.tsv.
  water_plate  cases/hydrostatic_elastic_plate.toml's plate (0.2 x 0.015,
               E = 3.3 MPa, nu = 0, clamped end faces) under its weight and
               0.1 m of water, geometrically nonlinear (total Lagrangian,
               Newton): the mid-span sag at mid-thickness; -dead: the water
               as a dead uniform load (the linear beam's), -hydrostatic (the
               default): its pressure on the sagging face.

Needs numpy and scipy (pip install numpy scipy), from the repository root:
  python3 tools/fe_reference.py [cantilever|plate|sag|root_step|large[-neo|-svk|-paper]|water_plate[-dead|-hydrostatic][-paper|-svk]]
"""
import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

GAUSS = (np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)]), np.array([5.0, 8.0, 5.0]) / 9.0)


def d_matrix(e, nu, plane_strain):
    if plane_strain:
        c = e / ((1 + nu) * (1 - 2 * nu))
        return c * np.array([[1 - nu, nu, 0], [nu, 1 - nu, 0], [0, 0, (1 - 2 * nu) / 2]])
    c = e / (1 - nu * nu)
    return c * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])


def lagrange3(s):
    """Quadratic Lagrange shape functions on nodes -1, 0, 1 and derivatives."""
    n = np.array([0.5 * s * (s - 1), 1 - s * s, 0.5 * s * (s + 1)])
    dn = np.array([s - 0.5, -2 * s, s + 0.5])
    return n, dn


class Mesh:
    """A rectangle [x0, x0 + lx] x [y0, y0 + ly] of nx x ny Q9 elements."""

    def __init__(self, x0, y0, lx, ly, nx, ny):
        self.nnx, self.nny = 2 * nx + 1, 2 * ny + 1
        xs = np.linspace(x0, x0 + lx, self.nnx)
        ys = np.linspace(y0, y0 + ly, self.nny)
        self.x, self.y = [a.ravel() for a in np.meshgrid(xs, ys, indexing="ij")]
        self.hx, self.hy = lx / nx, ly / ny
        conn = []
        for i in range(nx):
            for j in range(ny):
                conn.append([(2 * i + a) * self.nny + 2 * j + b for a in range(3) for b in range(3)])
        self.conn = np.array(conn)
        self.n = len(self.x)

    def node(self, x, y):
        return int(np.argmin((self.x - x) ** 2 + (self.y - y) ** 2))

    def assemble(self, d, rho):
        """Stiffness and consistent mass (per unit thickness), 2 dof per node."""
        ke = np.zeros((18, 18))
        me = np.zeros((18, 18))
        jac = self.hx * self.hy / 4
        for gi, wi in zip(*GAUSS):
            for gj, wj in zip(*GAUSS):
                nx_, dnx = lagrange3(gi)
                ny_, dny = lagrange3(gj)
                n = np.outer(nx_, ny_).ravel()
                dndx = np.outer(dnx, ny_).ravel() * 2 / self.hx
                dndy = np.outer(nx_, dny).ravel() * 2 / self.hy
                b = np.zeros((3, 18))
                b[0, 0::2] = dndx
                b[1, 1::2] = dndy
                b[2, 0::2] = dndy
                b[2, 1::2] = dndx
                ke += wi * wj * jac * b.T @ d @ b
                nn = np.zeros((2, 18))
                nn[0, 0::2] = n
                nn[1, 1::2] = n
                me += wi * wj * jac * rho * nn.T @ nn
        dofs = np.stack([2 * self.conn, 2 * self.conn + 1], axis=2).reshape(len(self.conn), 18)
        rows = np.repeat(dofs, 18, axis=1).ravel()
        cols = np.tile(dofs, (1, 18)).ravel()
        k = sp.csr_matrix((np.tile(ke.ravel(), len(dofs)), (rows, cols)), shape=(2 * self.n, 2 * self.n))
        m = sp.csr_matrix((np.tile(me.ravel(), len(dofs)), (rows, cols)), shape=(2 * self.n, 2 * self.n))
        return k, m

    def edge_load(self, x, ly, y0, shape):
        """Consistent nodal loads of a traction t_y(y) = shape(y) on the edge x."""
        f = np.zeros(2 * self.n)
        ny = (self.nny - 1) // 2
        hy = ly / ny
        for j in range(ny):
            nodes = [self.node(x, y0 + j * hy + k * hy / 2) for k in range(3)]
            for g, w in zip(*GAUSS):
                n, _ = lagrange3(g)
                y = y0 + j * hy + (g + 1) * hy / 2
                for k in range(3):
                    f[2 * nodes[k] + 1] += w * hy / 2 * n[k] * shape(y)
        return f


def _edge_nodes_weights(self, x, nodes):
    """Nodes on the edge x and the consistent weights of a uniform traction
    of unit resultant over it."""
    f = np.zeros(self.n)
    ny = (self.nny - 1) // 2
    ly = self.y.max() - self.y.min()
    y0 = self.y.min()
    hy = ly / ny
    for j in range(ny):
        ids = [self.node(x, y0 + j * hy + k * hy / 2) for k in range(3)]
        for k, wk in enumerate((1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0)):
            f[ids[k]] += wk * hy / ly
    return nodes, f[nodes]


Mesh.edge_nodes_weights = _edge_nodes_weights


def solve_fixed(k, f, fixed):
    free = np.setdiff1d(np.arange(k.shape[0]), fixed)
    u = np.zeros(k.shape[0])
    u[free] = spla.spsolve(k[free][:, free].tocsc(), f[free])
    return u


def clamped_dofs(mesh, x):
    nodes = np.where(np.abs(mesh.x - x) < 1e-12)[0]
    return np.concatenate([2 * nodes, 2 * nodes + 1])


def cantilever(refine):
    l, h, e, nu = 0.1, 0.01, 1.0e6, 0.3
    mesh = Mesh(0.0, -h / 2, l, h, 10 * refine, refine)
    k, _ = mesh.assemble(d_matrix(e, nu, False), 1000.0)
    p = 1.0  # N per unit thickness
    # Parabolic shear, resultant -p: t_y = -3 p / (2 h) (1 - 4 y^2 / h^2).
    f = mesh.edge_load(l, h, -h / 2, lambda y: -1.5 * p / h * (1 - 4 * y * y / (h * h)))
    u = solve_fixed(k, f, clamped_dofs(mesh, 0.0))
    i = h ** 3 / 12
    return u[2 * mesh.node(l, 0.0) + 1] / (-p * l ** 3 / (3 * e * i))


def plate(refine):
    l, h, e, nu, rho = 0.2, 0.02, 1.998e6, 0.3975, 1000.0
    mesh = Mesh(0.0, -h / 2, l, h, 10 * refine, refine)
    k, m = mesh.assemble(d_matrix(e, nu, True), rho)
    fixed = clamped_dofs(mesh, 0.0)
    free = np.setdiff1d(np.arange(k.shape[0]), fixed)
    w2, _ = spla.eigsh(k[free][:, free].tocsc(), k=1, M=m[free][:, free].tocsc(), sigma=0.0, which="LM")
    period = 2 * np.pi / np.sqrt(w2[0])
    c0 = np.sqrt(e / (3 * (1 - 2 * nu)) / rho)
    return period * c0 / l


def sag(refine):
    l, t, e, nu, rho, g = 0.2, 0.015, 1.0e7, 0.0, 1000.0, 9.81
    mesh = Mesh(0.0, -t, l, t, 14 * refine, refine)
    k, m = mesh.assemble(d_matrix(e, nu, True), rho)
    f = np.zeros(k.shape[0])
    f[1::2] = -g * (m @ np.tile([0.0, 1.0], mesh.n))[1::2]
    fixed = np.concatenate([clamped_dofs(mesh, 0.0), clamped_dofs(mesh, l)])
    u = solve_fixed(k, f, fixed)
    q = rho * g * t
    ei = e * t ** 3 / 12
    kappa_ga = 5.0 / 6.0 * e / 2 * t
    timoshenko = q * l ** 4 / (384 * ei) + q * l * l / (8 * kappa_ga)
    return -u[2 * mesh.node(l / 2, -t / 2) + 1] / timoshenko


def root_step(refine, end=0.04, dt=1.0e-5, csv=None):
    """The obstacle's dynamic answer to a sudden load at its root (see the
    module's docstring). Returns (min u_x, its time, u_x at `end`) of the top
    right corner."""
    w, l, e, rho, fx, a = 0.012, 0.08, 1.0e6, 2500.0, 300.0, 0.012
    mesh = Mesh(0.0, 0.0, w, l, 3 * refine, 20 * refine)
    k, m = mesh.assemble(d_matrix(e, 0.0, True), rho)
    # Consistent loads of the traction t_x = fx / a on x = 0, 0 <= y <= a
    # (element edges fall on y = a).
    f = np.zeros(2 * mesh.n)
    hy = mesh.hy
    for j in range(int(round(a / hy))):
        nodes = [mesh.node(0.0, j * hy + q * hy / 2) for q in range(3)]
        for g, wg in zip(*GAUSS):
            n, _ = lagrange3(g)
            for q in range(3):
                f[2 * nodes[q]] += wg * hy / 2 * n[q] * fx / a
    fixed = np.concatenate([2 * np.where(mesh.y < 1e-12)[0], 2 * np.where(mesh.y < 1e-12)[0] + 1])
    free = np.setdiff1d(np.arange(2 * mesh.n), fixed)
    kf, mf, ff = k[free][:, free].tocsc(), m[free][:, free].tocsc(), f[free]
    solve = spla.factorized((kf + 4.0 / dt**2 * mf).tocsc())
    nf = len(free)
    u, v = np.zeros(nf), np.zeros(nf)
    acc = spla.spsolve(mf, ff - kf @ u)
    tip = int(np.searchsorted(free, 2 * mesh.node(w, l)))
    out = [(0.0, 0.0)]
    for s in range(1, int(round(end / dt)) + 1):
        rhs = ff + mf @ (4.0 / dt**2 * u + 4.0 / dt * v + acc)
        un = solve(rhs)
        an = 4.0 / dt**2 * (un - u) - 4.0 / dt * v - acc
        v = v + 0.5 * dt * (acc + an)
        u, acc = un, an
        out.append((s * dt, u[tip]))
    if csv:
        with open(csv, "w") as fh:
            fh.write("# The elastic obstacle of paper 5.5 alone (cases/elastic_obstacle_root_load.toml): 0.012 x 0.08 m, plane strain,\n")
            fh.write("# nu = 0, E = 1e6 Pa, rho = 2500, clamped on its bottom face; 300 N/m applied at t = 0 on the lower 12 mm of its left face.\n")
            fh.write(f"# 2-D linear elasticity by Q9 finite elements ({3 * refine} x {20 * refine}, 3 x 3 Gauss, consistent mass), Newmark average\n")
            fh.write(f"# acceleration, dt = {dt:g} s: python3 tools/fe_reference.py root_step (converged: 3, 6 and 12 elements across agree to 0.01 mm, halving dt moves it by 0.001 mm)\n")
            fh.write("# columns: t [s]\tux_top_right [m]\n")
            for t, x in out[::10]:
                fh.write(f"{t:.6f}\t{x:.6e}\n")
    kmin = min(range(len(out)), key=lambda q: out[q][1])
    return out[kmin][1], out[kmin][0], out[-1][1]


def pk1(f, law, mu, lam):
    """First Piola-Kirchhoff stress of 2-D deformation gradients f (..., 2, 2),
    with the solver's laws (solid-server/src/stress.rs)."""
    eye = np.eye(2)
    ft = np.swapaxes(f, -1, -2)
    if law == "neo":
        c = ft @ f
        ci = np.linalg.inv(c)
        lnj = np.log(np.linalg.det(f))[..., None, None]
        s = mu * (eye - ci) + lam * lnj * ci
        return f @ s
    if law == "svk":
        e = 0.5 * (ft @ f - eye)
        s = lam * np.trace(e, axis1=-2, axis2=-1)[..., None, None] * eye + 2 * mu * e
        return f @ s
    # the paper's: Hooke on the Euler-Almansi strain, P = J sigma F^-T
    fi = np.linalg.inv(f)
    fit = np.swapaxes(fi, -1, -2)
    e = 0.5 * (eye - fit @ fi)
    sig = lam * np.trace(e, axis1=-2, axis2=-1)[..., None, None] * eye + 2 * mu * e
    return np.linalg.det(f)[..., None, None] * sig @ fit


class TotalLagrangian:
    """Static total-Lagrangian finite elements on a Q9 mesh: internal forces
    and their tangent (Newton, with a finite-difference material tangent)
    for the solver's constitutive laws (pk1)."""

    def __init__(self, mesh, law, mu, lam):
        self.mesh, self.law, self.mu, self.lam = mesh, law, mu, lam
        ne = len(mesh.conn)
        self.dofs = np.stack([2 * mesh.conn, 2 * mesh.conn + 1], axis=2).reshape(ne, 18)
        self.rows = np.repeat(self.dofs, 18, axis=1).ravel()
        self.cols = np.tile(self.dofs, (1, 18)).ravel()
        # G maps the 18 element dofs to the 4 entries of grad u (row-major) at each Gauss point.
        self.gs, self.ws = [], []
        for gi, wi in zip(*GAUSS):
            for gj, wj in zip(*GAUSS):
                nx_, dnx = lagrange3(gi)
                ny_, dny = lagrange3(gj)
                dndx = np.outer(dnx, ny_).ravel() * 2 / mesh.hx
                dndy = np.outer(nx_, dny).ravel() * 2 / mesh.hy
                g = np.zeros((4, 18))
                g[0, 0::2], g[1, 0::2], g[2, 1::2], g[3, 1::2] = dndx, dndy, dndx, dndy
                self.gs.append(g)
                self.ws.append(wi * wj * mesh.hx * mesh.hy / 4)

    def internal(self, u):
        """Internal nodal forces at displacement u and their tangent."""
        ne, n = len(self.dofs), 2 * self.mesh.n
        ue = u[self.dofs]
        fint = np.zeros((ne, 18))
        kel = np.zeros((ne, 18, 18))
        for g, w in zip(self.gs, self.ws):
            f = np.eye(2) + (ue @ g.T).reshape(ne, 2, 2)
            p = pk1(f, self.law, self.mu, self.lam)
            fint += w * p.reshape(ne, 4) @ g
            eps = 1e-7
            a = np.zeros((ne, 4, 4))
            for m in range(4):
                d = np.zeros(4)
                d[m] = eps
                a[:, :, m] = (pk1(f + d.reshape(2, 2), self.law, self.mu, self.lam) - pk1(f - d.reshape(2, 2), self.law, self.mu, self.lam)).reshape(ne, 4) / (2 * eps)
            kel += w * np.einsum("ai,eab,bj->eij", g, a, g)
        r = np.zeros(n)
        np.add.at(r, self.dofs.ravel(), fint.ravel())
        return r, sp.csr_matrix((kel.ravel(), (self.rows, self.cols)), shape=(n, n))

    def solve(self, u, fext, free, scale):
        """Newton to equilibrium with the external forces fext(u) (a follower
        load is refreshed every iteration, its own tangent left out)."""
        for _ in range(60):
            fint, kk = self.internal(u)
            r = fext(u) - fint
            du = np.zeros_like(u)
            du[free] = spla.spsolve(kk[free][:, free].tocsc(), r[free])
            u = u + du
            if np.abs(du).max() < 1e-11 * scale:
                return u
        raise RuntimeError("Newton did not converge")


def large_deflection(refine, alpha=10.0, law="neo", steps=40):
    """Paper 5.3: L = 0.1, H = 0.01, plane stress, nu = 0.3, a dead tip load
    F L^2 / (E I) = alpha spread evenly over the end face; total Lagrangian,
    Newton with a finite-difference material tangent. Returns (u_x, u_y) / L
    at (L, 0)."""
    l, h, e, nu = 0.1, 0.01, 1.0e6, 0.3
    mesh = Mesh(0.0, -h / 2, l, h, 10 * refine, refine)
    tl = TotalLagrangian(mesh, law, e / (2 * (1 + nu)), e * nu / (1 - nu * nu))
    free = np.setdiff1d(np.arange(2 * mesh.n), clamped_dofs(mesh, 0.0))
    end = np.where(np.abs(mesh.x - l) < 1e-12)[0]
    p_total = alpha * e * h ** 3 / 12 / l ** 2
    f_unit = np.zeros(2 * mesh.n)
    f_unit[2 * mesh.edge_nodes_weights(l, end)[0] + 1] = -mesh.edge_nodes_weights(l, end)[1]
    u = np.zeros(2 * mesh.n)
    tip = mesh.node(l, 0.0)
    for k in range(1, steps + 1):
        u = tl.solve(u, lambda _u, k=k: f_unit * p_total * k / steps, free, l)
    return u[2 * tip] / l, u[2 * tip + 1] / l


def water_plate(refine, law="paper", load="hydrostatic", steps=5, e=3.3e6):
    """cases/hydrostatic_elastic_plate.toml: a plate 0.2 x 0.015 m (E = 3.3 MPa,
    nu = 0, rho 1000; nu = 0 makes plane strain and plane stress one) clamped
    on its end faces x = 0 and 0.2, under its own weight and 0.1 m of water,
    geometrically nonlinear (total Lagrangian). load = "dead": the water as a
    uniform vertical traction rho_w g h on the top face (the linear beam's
    load); "hydrostatic": the water's pressure rho_w g (h + s - mean s) on
    the deformed top face, along its normal, where s is the face's sag (the
    water deepens over the sag, and its surface falls by the sag's mean).
    Returns the sag at mid-span, mid-thickness (0.1, -0.0075)."""
    l, t, rho, rho_w, h, g = 0.2, 0.015, 1000.0, 1000.0, 0.1, 9.81
    mesh = Mesh(0.0, -t, l, t, 14 * refine, refine)
    tl = TotalLagrangian(mesh, law, e / 2, 0.0)
    _, m = mesh.assemble(d_matrix(e, 0.0, True), rho)
    weight = np.zeros(2 * mesh.n)
    weight[1::2] = -g * (m @ np.tile([0.0, 1.0], mesh.n))[1::2]
    free = np.setdiff1d(np.arange(2 * mesh.n), np.concatenate([clamped_dofs(mesh, 0.0), clamped_dofs(mesh, l)]))
    nx = (mesh.nnx - 1) // 2
    top = [[(2 * i + a) * mesh.nny + mesh.nny - 1 for a in range(3)] for i in range(nx)]

    def water(u):
        f = np.zeros(2 * mesh.n)
        ux, uy = u[0::2], u[1::2]
        quad = []
        for nodes in top:
            for gp, wg in zip(*GAUSS):
                nn, dn = lagrange3(gp)
                sag = -nn @ uy[nodes]
                quad.append((nodes, nn, dn, wg, sag))
        mean_sag = sum(wg * mesh.hx / 2 * sag for _, _, _, wg, sag in quad) / l
        for nodes, nn, dn, wg, sag in quad:
            if load == "dead":
                f[2 * np.array(nodes) + 1] -= wg * mesh.hx / 2 * nn * rho_w * g * h
                continue
            p = rho_w * g * (h + sag - mean_sag)
            dx = dn @ (mesh.x[nodes] + ux[nodes])
            dy = dn @ (mesh.y[nodes] + uy[nodes])
            # -p n ds with n ds = (-dy, dx) dxi on a face run in +x with the solid below.
            f[2 * np.array(nodes)] += wg * nn * p * dy
            f[2 * np.array(nodes) + 1] -= wg * nn * p * dx
        return f

    u = np.zeros(2 * mesh.n)
    for k in range(1, steps + 1):
        u = tl.solve(u, lambda v, k=k: (weight + water(v)) * k / steps, free, l)
    return -u[2 * mesh.node(l / 2, -t / 2) + 1]


def main():
    which = sys.argv[1:] or ["cantilever", "plate", "sag"]
    for name in which:
        if name.startswith("large"):
            law = name.split("-")[1] if "-" in name else "neo"
            for refine in (2, 4, 8):
                ux, uy = large_deflection(refine, law=law)
                print(f"large deflection ({law}) elements through the thickness {refine:3d}: u_x/L = {ux:.4f}, u_y/L = {uy:.4f}", flush=True)
            continue
        if name.startswith("water_plate"):
            # water_plate[-dead|-hydrostatic][-paper|-svk]
            parts = name.split("-")[1:]
            load = next((q for q in parts if q in ("dead", "hydrostatic")), "hydrostatic")
            law = next((q for q in parts if q in ("paper", "svk", "neo")), "paper")
            for refine in (2, 4, 8):
                w = water_plate(refine, law=law, load=load)
                print(f"water_plate ({load}, {law}) elements through the thickness {refine:3d}: w_mid = {w * 1e3:.4f} mm", flush=True)
            continue
        if name == "root_step":
            for refine in (1, 2, 4):
                umin, tmin, uend = root_step(refine, csv="cases/reference/fe_q9_obstacle_root_step_ux.tsv" if refine == 4 else None)
                print(f"root_step  elements through the width {3 * refine:3d}: top right u_x min {umin * 1e3:.3f} mm at {tmin:.4f} s, {uend * 1e3:.3f} mm at 0.04 s", flush=True)
            continue
        fn = {"cantilever": cantilever, "plate": plate, "sag": sag}[name]
        for refine in (4, 8, 16):
            print(f"{name:10s} elements through the thickness {refine:3d}: {fn(refine):.5f}", flush=True)


if __name__ == "__main__":
    main()
