"""Checks a cosim log with the stock Python MCAP tools (tests/tests/log_tools.rs
runs it): the Foxglove view topic decodes against the published schema name
foxglove.PointCloud with the fields it declares, and the exchange topics
unpack to SolidKinematics and FluidLoads of the coupling set's length whose
pressures are those of the point cloud logged at the same time, bit for bit.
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
    k = names.index("pressure")
    pressures[round(t * 1e9)] = [cloud.data[i * cloud.point_stride + 8 * k:i * cloud.point_stride + 8 * k + 8] for i in range(n_coupling)]
    clouds += 1
steps, matched = 0, 0
for t, kin, loads, t_end in exchanges(path):
    assert len(kin.x) == n_coupling and len(loads.pressure) == n_coupling, (len(kin.x), len(loads.pressure))
    cloud = pressures.get(round(t_end * 1e9))
    if cloud is not None:
        assert cloud == [struct.pack("<d", p) for p in loads.pressure], f"t = {t_end}: the unpacked pressures differ from the point cloud's"
        matched += 1
    steps += 1
assert clouds > 0 and steps > 0 and matched == clouds, (clouds, steps, matched)
print(f"point clouds {clouds}, steps {steps}, clouds matching the unpacked loads {matched}")
