"""Device files: the shipped RM3 and OSWEC read; a bad file is refused with every problem."""

import tomllib

import pytest

from hexsim_common.errors import HexsimInputError, HexsimInputErrors
from hydro_fmu.device.file import DEVICES_DIR, device_from_dict, load_device


def test_shipped_devices_read():
    rm3 = load_device("rm3")
    assert [b.name for b in rm3.bodies] == ["float", "spar"]
    assert rm3.database_format == "wamit" and rm3.rho == 1000.0
    pto = next(j for j in rm3.joints if j.pto is not None)
    assert (pto.type, pto.parent, pto.child, pto.pto.damping) == (
        "prismatic",
        "spar",
        "float",
        1.2e6,
    )
    oswec = load_device(DEVICES_DIR / "oswec" / "oswec.toml")
    assert oswec.database_format == "capytaine"
    assert [j.type for j in oswec.joints] == ["fixed", "revolute"]
    assert oswec.joints[1].pto.damping == 12000.0


BAD = """
name = "bad device"
colour = "red"
hydrostatics_rest = "design"
[database]
file = "missing.out"
[[bodies]]
name = "a"
mass = -3
cog = [0, 0]
inertia = [1, 1, 1]
[[bodies]]
name = "b"
mass = "equilibrium"
inertia = [[1, 2, 0], [0, 1, 0], [0, 0, 1]]
cog = [0, 0, 0]
hydrostatics_mass = 0
hydrostatics_cog = [0, 0]
[[joints]]
name = "j1"
type = "hinge"
parent = "ground"
child = "a"
[[joints]]
name = "j2"
type = "fixed"
parent = "c"
child = "b"
[joints.pto]
damping = 1.0
[[joints]]
name = "j3"
type = "revolute"
parent = "b"
child = "b"
point = [0, 0, 0]
axis = [0, 0, 0]
[[load_points]]
name = "p"
body = "nowhere"
point = [0, 0, 0]
"""


def test_bad_file_lists_every_problem(tmp_path):
    with pytest.raises(HexsimInputErrors) as info:
        device_from_dict(tomllib.loads(BAD), tmp_path, source="bad.toml")
    text = str(info.value)
    expected = [
        "name: must be an identifier",
        "device.colour: unknown key",
        "hydrostatics_rest: must be one of database, mesh, got 'design'",
        "body b.hydrostatics_mass: must be > 0",
        "body b.hydrostatics_cog: must be a list of 3 numbers",
        "database.file:",
        "body a.mass: must be > 0",
        "body a.cog: must be a list of 3 numbers",
        "body b.inertia: 3x3 inertia tensor must be symmetric",
        "joint j1.type: must be one of",
        "joint j2.pto: a PTO needs a revolute or prismatic joint",
        "joint j3.axis: must not be zero",
        "load_points[0].body: 'nowhere' is not a body",
    ]
    for e in expected:
        assert e in text, e
    assert len(info.value.errors) >= len(expected)


def test_tree_problems(tmp_path):
    base = """
name = "t"
[database]
file = "db.h5"
format = "bemio"
[[bodies]]
name = "a"
mass = 1.0
inertia = [1, 1, 1]
cog = [0, 0, 0]
[[bodies]]
name = "b"
mass = 1.0
inertia = [1, 1, 1]
cog = [0, 0, 0]
"""
    (tmp_path / "db.h5").write_bytes(b"")
    loop = (
        base
        + """
[[joints]]
name = "j1"
type = "free"
parent = "b"
child = "a"
[[joints]]
name = "j2"
type = "free"
parent = "a"
child = "b"
"""
    )
    with pytest.raises(HexsimInputErrors, match="joint loop"):
        device_from_dict(tomllib.loads(loop), tmp_path)
    orphan = (
        base
        + """
[[joints]]
name = "j1"
type = "free"
parent = "ground"
child = "a"
"""
    )
    with pytest.raises(HexsimInputErrors, match="body b: no joint has it as child"):
        device_from_dict(tomllib.loads(orphan), tmp_path)


def test_missing_device_names_the_shipped_ones():
    with pytest.raises(HexsimInputError, match="shipped: oswec, rm3"):
        load_device("no_such_device")


def test_load_point_named_like_a_body_is_refused(tmp_path):
    data = tomllib.loads((DEVICES_DIR / "oswec" / "oswec.toml").read_text())
    data["load_points"][0]["name"] = "flap"
    with pytest.raises(HexsimInputErrors, match="load point flap: a body or joint has this name"):
        device_from_dict(data, DEVICES_DIR / "oswec")


def test_device_info_command(capsys):
    from orchestrator.cli import main

    assert main(["device", "info", "oswec", "--periods", "8"]) == 0
    out = capsys.readouterr().out
    assert "coordinates pto_angle" in out and "natural periods [s]: 19.41" in out
    assert main(["device", "info", "no_such_device"]) == 2


def test_bad_fmu_table_lists_every_problem():
    """The [fmu] table of a device file (hydro_fmu.device.interface): each bad key reported at
    once, naming it."""
    data = tomllib.loads((DEVICES_DIR / "rm3" / "rm3.toml").read_text())
    base = DEVICES_DIR / "rm3"
    data["fmu"] = {
        "names": {"float_z": "heave", "spar_z": "heave", "pto_force": "1bad"},
        "load_inputs": [{"point": "nowhere", "prefix": "a"}, {"point": "x"}],
        "accelerations": ["nowhere"],
        "parameters": {"internal_step": "fast"},
        "jonswap_band": "wide",
        "colour": 1,
    }
    with pytest.raises(HexsimInputErrors) as info:
        device_from_dict(data, base, source="rm3 with a bad [fmu]")
    text = str(info.value)
    for e in [
        "fmu.colour: unknown key",
        "fmu.names.pto_force: must be an identifier",
        "fmu.load_inputs[0].point: 'nowhere' is not a load point",
        "fmu.load_inputs[1]: must be a table of point and prefix",
        "fmu.accelerations: must be a list of load points",
        "fmu.parameters: must be a table of numbers or booleans",
        "fmu.jonswap_band: must be one of",
    ]:
        assert e in text, e
    assert load_device("rm3").fmu.names == {}  # the shipped files keep the device's names


def test_fmu_names_of_no_variable_are_refused_by_the_slave(tmp_path):
    """A device FMU whose [fmu] table renames or sets what the device has not: refused when the
    slave is made (at build time), listing the names."""
    from hydro_fmu.device_slave import DEVICE_FILE, HexsimDevice

    rm3 = DEVICES_DIR / "rm3"
    text = (rm3 / "rm3.toml").read_text()
    for name in ("rm3.out", "float.stl", "plate.stl"):
        text = text.replace(f'"{name}"', f'"{(rm3 / name).as_posix()}"')
    text += '\n[fmu]\nparameters = { wave_size = 1.0 }\nnames = { float_q = "heave" }\n'
    (tmp_path / DEVICE_FILE).write_text(text)
    with pytest.raises(HexsimInputError, match=r"not variables of this device: \['float_q', "
                       r"'wave_size'\]"):  # fmt: skip
        HexsimDevice(instance_name="x", resources=str(tmp_path))
    (tmp_path / DEVICE_FILE).write_text(text.replace("wave_size", "internal_step")
                                        .replace("float_q", "float_z"))  # fmt: skip
    slave = HexsimDevice(instance_name="y", resources=str(tmp_path))
    assert slave.heave == 0.0 and slave.internal_step == 1.0 and not hasattr(slave, "float_z")
    # one published name for two outputs: refused; for two parameters of one unit: one
    # parameter setting both (today's drag_translation)
    base = text.replace("wave_size", "internal_step")
    two = 'float_z = "heave", spar_z = "heave"'
    (tmp_path / DEVICE_FILE).write_text(base.replace('float_q = "heave"', two))
    with pytest.raises(HexsimInputError, match="'heave' published for variables that are not "
                       "parameters of one unit"):  # fmt: skip
        HexsimDevice(instance_name="z", resources=str(tmp_path))
    heave, pto = "spar_floating_heave_quadratic_drag", "pto_position_quadratic_drag"
    two = f'{heave} = "cz", {pto} = "cz"'
    (tmp_path / DEVICE_FILE).write_text(base.replace('float_q = "heave"', two))
    slave = HexsimDevice(instance_name="w", resources=str(tmp_path))
    slave.cz = 5.0
    assert slave.p(heave) == slave.p(pto) == 5.0


def test_database_file_must_fit_the_device_files_bodies(tmp_path):
    """The device FMU's ``database_file`` replaces the file's database under its bodies; one
    that does not fit them (our platform's for RM3's float and spar) is refused at
    initialisation, naming the parameter and both files."""
    from hydro_fmu.device_slave import DEVICE_FILE, HexsimDevice
    from hydro_fmu.io.bemio import BASELINE_FILE

    rm3 = DEVICES_DIR / "rm3"
    text = (rm3 / "rm3.toml").read_text()
    for name in ("rm3.out", "float.stl", "plate.stl"):
        text = text.replace(f'"{name}"', f'"{(rm3 / name).as_posix()}"')
    (tmp_path / DEVICE_FILE).write_text(text)
    slave = HexsimDevice(instance_name="db", resources=str(tmp_path))
    slave.database_file = str(BASELINE_FILE)
    why = (r"(?s)database_file: .*baseline_hydro.h5 does not fit the bodies of device file "
           r".*device.toml: .*'float' is not one of the database's bodies")  # fmt: skip
    with pytest.raises(HexsimInputError, match=why):
        slave.initialize()
    slave.database_file = str(tmp_path / "none.h5")
    with pytest.raises(HexsimInputError, match="database_file: hydro database not found"):
        slave.initialize()
