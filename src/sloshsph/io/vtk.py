"""ParaView output: ``vtk/particles_NNNNNN.vtp`` per snapshot and ``vtk/particles.pvd``.

XML PolyData written with plain Python (base64 inline binary), so that ParaView output
does not make the ``vtk`` package a run-time dependency.
"""

from __future__ import annotations

import base64
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .files import atomic_write_text
from .records import float_vector

__all__ = ["PVD_NAME", "VTK_FOLDER", "VTKSeriesWriter"]

VTK_FOLDER = "vtk"
PVD_NAME = "particles.pvd"
VTP_PREFIX = "particles_"


def _b64_array(arr: np.ndarray) -> str:
    """VTK 'binary' inline encoding: base64(UInt64 byte count) then base64(raw bytes).

    Header and data are encoded separately, as VTK's own writer does, because its
    reader decodes the header on its own before seeking to the data.
    """
    raw = np.ascontiguousarray(arr).tobytes()
    header = np.array([len(raw)], dtype="<u8").tobytes()
    return base64.b64encode(header).decode("ascii") + base64.b64encode(raw).decode("ascii")


def _data_array(name: str | None, arr: np.ndarray, n_components: int = 1) -> str:
    vtk_type = {"f8": "Float64", "i8": "Int64"}[arr.dtype.str[1:]]
    name_attr = f' Name="{name}"' if name else ""
    return (
        f'<DataArray type="{vtk_type}"{name_attr} NumberOfComponents="{n_components}" '
        f'format="binary">{_b64_array(arr)}</DataArray>'
    )


class VTKSeriesWriter:
    """ParaView output: ``vtk/particles_NNNNNN.vtp`` per snapshot and ``vtk/particles.pvd``.

    Each .vtp is XML PolyData: one point (with a vertex cell, so ParaView draws it) per
    particle at (x, y, 0), point data ``velocity`` (3 components, w = 0), ``pressure``,
    ``density`` and any further scalar fields under their own names. The .pvd collection
    is rewritten atomically after every snapshot so an interrupted run still opens.
    """

    #: fields.key -> VTK array name for the standard scalars.
    _SCALAR_NAMES = {"p": "pressure", "rho": "density"}

    def __init__(self, folder: str | os.PathLike, resume_entries: int | None = None) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.entries: list[tuple[float, str]] = []
        self._closed = False
        if resume_entries is not None:
            self._reopen(int(resume_entries))

    def _reopen(self, n_keep: int) -> None:
        """Continue a resumed run's series: keep the first ``n_keep`` snapshots of the
        collection file, delete the .vtp files written after the checkpoint."""
        pvd = self.folder / PVD_NAME
        entries = []
        if pvd.is_file():
            for item in ET.parse(pvd).getroot().iter("DataSet"):
                entries.append((float(item.get("timestep")), item.get("file")))
        if len(entries) < n_keep:
            raise ValueError(f"{pvd} lists {len(entries)} snapshots, the checkpoint counted {n_keep}")
        self.entries = entries[:n_keep]
        keep = {name for _, name in self.entries}
        for path in self.folder.glob(f"{VTP_PREFIX}*.vtp"):
            if path.name not in keep:
                path.unlink()
        self._write_pvd()

    def append(
        self, t: float, x: np.ndarray, y: np.ndarray, fields: Mapping[str, np.ndarray]
    ) -> Path:
        """Write one snapshot and return its .vtp path.

        ``fields`` may hold u, v (written together as ``velocity``), p (``pressure``),
        rho (``density``) and other per-particle scalars.
        """
        if self._closed:
            raise ValueError(f"VTKSeriesWriter for {self.folder} is closed")
        x = np.asarray(x, dtype="<f8").reshape(-1)
        n = x.size
        y = float_vector(y, n, "y").astype("<f8")
        arrays: list[str] = []
        if ("u" in fields) != ("v" in fields):
            raise ValueError("velocity needs both u and v")
        if "u" in fields:
            vel = np.zeros((n, 3), dtype="<f8")
            vel[:, 0] = float_vector(fields["u"], n, "u")
            vel[:, 1] = float_vector(fields["v"], n, "v")
            arrays.append(_data_array("velocity", vel, 3))
        for key, values in fields.items():
            if key in ("u", "v"):
                continue
            name = self._SCALAR_NAMES.get(key, key)
            arrays.append(_data_array(name, float_vector(values, n, key).astype("<f8")))

        points = np.zeros((n, 3), dtype="<f8")
        points[:, 0], points[:, 1] = x, y
        connectivity = np.arange(n, dtype="<i8")
        offsets = np.arange(1, n + 1, dtype="<i8")
        time_value = np.array([float(t)], dtype="<f8")
        attrs = ""
        if "u" in fields:
            attrs += ' Vectors="velocity"'
        if "p" in fields:
            attrs += ' Scalars="pressure"'
        text = "\n".join(
            [
                '<?xml version="1.0"?>',
                '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian"'
                ' header_type="UInt64">',
                "<PolyData>",
                f"<FieldData>{_data_array('TimeValue', time_value)}</FieldData>",
                f'<Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" '
                'NumberOfStrips="0" NumberOfPolys="0">',
                f"<PointData{attrs}>",
                *arrays,
                "</PointData>",
                f"<Points>{_data_array('Points', points, 3)}</Points>",
                "<Verts>",
                _data_array("connectivity", connectivity),
                _data_array("offsets", offsets),
                "</Verts>",
                "</Piece>",
                "</PolyData>",
                "</VTKFile>",
                "",
            ]
        )
        name = f"{VTP_PREFIX}{len(self.entries):06d}.vtp"
        path = self.folder / name
        path.write_text(text, encoding="ascii")
        self.entries.append((float(t), name))
        self._write_pvd()
        return path

    def _write_pvd(self) -> None:
        root = ET.Element(
            "VTKFile", type="Collection", version="0.1", byte_order="LittleEndian"
        )
        collection = ET.SubElement(root, "Collection")
        for t, name in self.entries:
            ET.SubElement(
                collection, "DataSet", timestep=repr(t), group="", part="0", file=name
            )
        ET.indent(root)
        body = '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
        atomic_write_text(self.folder / PVD_NAME, body)

    def close(self) -> None:
        """Write the collection file (even for zero snapshots); further appends raise."""
        if not self._closed:
            self._write_pvd()
            self._closed = True

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
