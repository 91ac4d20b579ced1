"""The bundled record suite (models/data/suite.json): the files are the sources' bytes, both
PEER formats read, and the pairs are consistent."""

import hashlib
import json

import pytest
from fem.models.ground_motions import DATA

from fem.groundmotion import read_at2

# sha256 and (NPTS, DT) as models/data/README.md lists them
FILES = {
    "RSN1084_NORTHR_SCS052.AT2":
        ("fb21d7e78d9e3bbc275844bf81315ee4ee6416774b399ebab6d4322549e9ef02", 8773),
    "RSN1084_NORTHR_SCS142.AT2":
        ("506f476a9df4e14f9273942cff41d1949aff4cd71171abc7de0ad1e6b29dfea9", 8773),
    "RSN1162_KOCAELI_GYN000.AT2":
        ("4997674a6d9194621ad318a2b887d11029ff01f719392870b30c8e1966a3505c", 5096),
    "RSN1162_KOCAELI_GYN090.AT2":
        ("090866571b42ee9036cb9c2988ead2ae1ddb4403308bc78e305a22cacb9deeee", 5096),
    "RSN125_FRIULI.A_A-TMZ000.AT2":
        ("2b02a242b25a0856a9c1378cb0bf31c7c4fcdf1788b14407253afdfea7ada76e", 7277),
    "RSN125_FRIULI.A_A-TMZ270.AT2":
        ("d183515c936536cba93d8e5f540bca12abf588c0da798cb343a48961aac1fb1d", 7279),
    "RSN171_IMPVALL.H_H-EMO000.AT2":
        ("556d36005f8256142781b4ca4c6749ed4668e4204a2beb7d4b091bd17ad89e0a", 8000),
    "RSN171_IMPVALL.H_H-EMO270.AT2":
        ("efcf03b8230619671dd77e7f9588b0a141050944f5d98b61b0b4188c4dcb3b41", 8000),
    "RSN1806_HECTOR_LF1090.AT2":
        ("edd37d01eb8c9d74bcf176924c2b2d939877f043bf284222406ef90776ec8b64", 9800),
    "RSN1806_HECTOR_LF1360.AT2":
        ("054dddb724a290432cb66a3fa13741566584f77ab55d5f73b5d0543c9617e71b", 9800),
    "RSN249_MAMMOTH.L_L-FIS000.AT2":
        ("4e1b5d7ec63be9acaab36489c85fc8e5f0fc09cac21e98a473caa5a75d1c831c", 2300),
    "RSN249_MAMMOTH.L_L-FIS090.AT2":
        ("b240368ca0df30c33a99eaf981bb7cc4de4f2514b093779e93d1a6f3e60057f0", 2300),
}


@pytest.mark.parametrize("name", sorted(FILES))
def test_nga_west2_records_are_the_source_files(name):
    sha, npts = FILES[name]
    assert hashlib.sha256((DATA / name).read_bytes()).hexdigest() == sha
    gm = read_at2(DATA / name)  # NGA-West2 format: "NPTS=   8773, DT=   .0050 SEC, ..."
    assert gm.npts == npts and gm.dt == 0.005 and gm.units == "g"
    assert gm.header[0] == "PEER NGA STRONG MOTION DATABASE RECORD"


def test_bundled_suite_has_seven_pairs_of_seven_events():
    suite = json.loads((DATA / "suite.json").read_text())
    assert len(suite) == 7
    events = set()
    for entry in suite:
        x, y = read_at2(DATA / entry["x"]), read_at2(DATA / entry["y"])
        assert x.dt == y.dt
        station_x, station_y = (m.header[1].rsplit(",", 1)[0] for m in (x, y))
        assert station_x == station_y  # two components of one station
        events.add(station_x.split(",")[0])
    assert len(events) == 7
