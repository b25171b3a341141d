"""Trajectories in extended XYZ, read back with ASE (Debian's python3-ase):
the frames are those asked for, and the positions are the session's: at
every frame, the disks left of the barrier, by species, are the counts of
the occupation sample at the same cycle."""

import pytest

ase_io = pytest.importorskip("ase.io")


def test_a_trajectory_opens_in_ase_with_the_sessions_frames(server, tmp_path):
    s = server.session(preset="panels4-C", seed=4)
    s.run(40)
    path = s.trajectory(tmp_path / "run.extxyz", every=2)  # cycles 0, 2, .., 40
    frames = ase_io.read(path, index=":", format="extxyz")
    assert len(frames) == 21
    series = s.occupation()
    by_cycle = {int(c): row for c, row in zip(series["cycle"], series.to_dict("records"))}
    config = s.config()
    barrier_x = config["box"]["width"] / 2
    for atoms in frames:
        cycle = atoms.info["cycle"]
        assert atoms.info["barrier_x"] == pytest.approx(barrier_x)
        assert len(atoms) == 90
        # The box as the lattice, its height as the file's y; all in the box.
        assert atoms.cell[0][0] == pytest.approx(config["box"]["width"])
        assert atoms.cell[1][1] == pytest.approx(config["box"]["height"])
        x, y = atoms.positions[:, 0], atoms.positions[:, 1]
        assert ((x >= 0) & (x <= config["box"]["width"])).all()
        radius = atoms.arrays["radius"]
        assert (y >= atoms.info["base_z"] + radius - 1e-9).all()
        if cycle == 0:
            continue  # the series starts at cycle 1
        row = by_cycle[round(cycle)]
        species = list(atoms.arrays["grain"])
        for name in ("light", "heavy"):
            left = sum(1 for sp, xi in zip(species, x) if sp == name and xi < barrier_x)
            assert left == row[f"left_{name}"], (cycle, name)
    # Velocities come along (cm/s), and the masses of the species.
    assert frames[-1].arrays["velo"].shape == (90, 3)
    assert set(frames[-1].arrays["mass"]) == {config["species"][0]["mass"],
                                             config["species"][1]["mass"]}
    s.delete()


def test_a_trajectory_beyond_the_bound_is_refused_naming_every(server):
    from granserve import ApiError
    s = server.session(preset="panels4-C")
    s.run(10)
    with pytest.raises(ApiError) as e:
        s.trajectory("/dev/null", every=0.001)
    assert e.value.status == 400 and e.value.field == "every"
    s.delete()
