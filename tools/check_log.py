"""Checks a cosim log with the stock Python MCAP tools (tests/tests/suite/log_tools.rs
runs it): the Foxglove view topic decodes against the published schema name
foxglove.PointCloud with the fields it declares, and the exchange topics
unpack to SolidKinematics and FluidLoads of the coupling set's length whose
positions, velocities and pressures are those of the point cloud logged at
the same time, bit for bit, and whose interface normals are unit vectors.
Prints one line of counts; exits non-zero on the first failure."""
import struct
import sys

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from cosim_log import exchanges, messages  # noqa: E402

path, n_coupling = sys.argv[1], int(sys.argv[2])
clouds, pressures = 0, {}
for topic, t, cloud, schema in messages(path, topics=["/interface/points"]):
    assert schema.name == "foxglove.PointCloud", schema.name
    names = [f.name for f in cloud.fields]
    assert names[:3] == ["x", "y", "z"] and "pressure" in names, names
    assert cloud.point_stride == 8 * len(names) and len(cloud.data) == n_coupling * cloud.point_stride, (cloud.point_stride, len(cloud.data))
    assert abs(cloud.timestamp.seconds + cloud.timestamp.nanos * 1e-9 - t) < 1e-9
    column = lambda name: [cloud.data[i * cloud.point_stride + 8 * names.index(name):][:8] for i in range(n_coupling)]
    pressures[round(t * 1e9)] = {name: column(name) for name in ["pressure", "x", "y", "vx", "vy"]}
    clouds += 1
steps, matched = 0, 0
for t, kin, loads, t_end in exchanges(path):
    assert len(kin.x) == n_coupling and len(loads.pressure) == n_coupling, (len(kin.x), len(loads.pressure))
    cloud = pressures.get(round(t_end * 1e9))
    if cloud is not None:
        for name, values in [("pressure", loads.pressure), ("x", kin.x), ("y", kin.y), ("vx", kin.vx), ("vy", kin.vy)]:
            assert cloud[name] == [struct.pack("<d", v) for v in values], f"t = {t_end}: the unpacked {name} differ from the point cloud's"
        matched += 1
    for nx, ny in zip(kin.normal_x, kin.normal_y):
        assert abs(nx * nx + ny * ny - 1.0) < 1e-12, f"t = {t}: an unpacked interface normal ({nx}, {ny}) is not a unit vector"
    steps += 1
assert clouds > 0 and steps > 0 and matched == clouds, (clouds, steps, matched)
print(f"point clouds {clouds}, steps {steps}, clouds matching the unpacked loads {matched}")
