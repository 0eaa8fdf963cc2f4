"""Export a two-stage model as an LBNL/WINDOW BSDF XML file on the Klems full basis.

Each matrix element is the BTDF (1/sr) averaged over the outgoing patch by projected
solid angle and over the incident patch (n_incident x n_incident Gauss-Legendre points,
1 = the patch centre), the way Radiance's bsdf2klems samples both patches:

    B[o, i] = (1 / (Lambda_o Lambda_i)) int_i int_o BRTF cos dOmega_o cos dOmega_i

so sum_o Lambda_o B[o, i] is tau_dh averaged over incident patch i.  Rows are outgoing
patches, columns incident patches (IncidentDataStructure "Columns"): the text lists row
after row.  Negative model values are written as 0 (Radiance's reader clips them too)
and reported.  Components written: "Transmission Front" (incidence on the measured side,
which faces the outside; WINDOW's front) and, if the model has a reflection part,
"Reflection Front"; optionally "Transmission Back" from reciprocity.  The XML layout
follows what Radiance's own bsdf2klems writes.
"""
from __future__ import annotations

import dataclasses
import datetime
import pathlib
from xml.sax.saxutils import escape

import numpy as np

import gonio

from ..models.quadrature import integrate_projected
from ..models.two_stage import TwoStageModel
from . import klems_basis as kb


@dataclasses.dataclass
class KlemsExport:
    """The matrices written and what was found while computing them."""

    path: pathlib.Path | None
    matrices: dict[str, np.ndarray]        # component -> (145 outgoing, 145 incident) BTDF, 1/sr
    hemispherical: dict[str, np.ndarray]   # component -> (145,) sum_o Lambda_o B[o, i]
    clipped_fraction: dict[str, float]     # projected-solid-angle-weighted share of negative values set to 0
    n_sub: int
    n_incident: int

    def to_dict(self) -> dict:
        return {"path": str(self.path) if self.path else None, "basis": kb.BASIS_NAME, "n_sub": self.n_sub,
                "n_incident": self.n_incident,
                "hemispherical": {k: [float(x) for x in v] for k, v in self.hemispherical.items()},
                "clipped_fraction": self.clipped_fraction}


def klems_matrix(model: TwoStageModel, component: str = "Transmission Front", n_sub: int = 8,
                 n_incident: int = 3, chunk: int = 24) -> tuple[np.ndarray, float]:
    """(145, 145) matrix [outgoing, incident] in 1/sr, and the share of negative values clipped."""
    inc_map, out_map = kb.component_maps(component)
    P = kb.patches()
    o_idx, o_vec, o_w = kb.patch_nodes(n_sub)
    x_out = o_vec * out_map
    if n_incident == 1:
        i_idx, i_vec, i_w = np.arange(kb.N_PATCHES), kb.centre_vectors(), np.ones(kb.N_PATCHES)
    else:
        i_idx, i_vec, i_w = kb.patch_nodes(n_incident)
    x_in = i_vec * inc_map
    matrix = np.zeros((kb.N_PATCHES, kb.N_PATCHES))
    neg, tot = 0.0, 0.0
    for start in range(0, x_in.shape[0], chunk):
        xi = x_in[start:start + chunk]
        vals = model.brtf(xi[:, None, :], x_out[None, :, :])          # (chunk, M)
        w = i_w[start:start + chunk, None] * o_w[None, :]
        neg += float(np.sum(np.where(vals < 0, -vals, 0.0) * w))
        tot += float(np.sum(np.abs(vals) * w))
        vals = np.maximum(vals, 0.0) * w
        # accumulate into [outgoing patch, incident patch]
        per_out = np.zeros((vals.shape[0], kb.N_PATCHES))
        np.add.at(per_out.T, o_idx, vals.T)
        np.add.at(matrix.T, i_idx[start:start + chunk], per_out)
    return matrix, (neg / tot if tot > 0 else 0.0)


def hemispherical_sums(matrix: np.ndarray) -> np.ndarray:
    """sum_o Lambda_o B[o, i] for each incident patch i."""
    return kb.patches()["projected_solid_angle"] @ matrix


def model_hemispherical_at_patches(model: TwoStageModel, component: str = "Transmission Front",
                                   **kw) -> np.ndarray:
    """tau_dh (or rho_dh) of the model itself at each incident patch centre, by the
    accurate hemispherical quadrature (for comparisons)."""
    inc_map, out_map = kb.component_maps(component)
    side_sign = 1.0 if "Reflection" in component else -1.0
    out = np.zeros(kb.N_PATCHES)
    for i, b in enumerate(kb.centre_vectors()):
        x_in = b * inc_map
        z_in = x_in[2]
        # the exiting hemisphere is the one with z of sign side_sign * sign(z_in)
        side = "reflection" if side_sign * np.sign(z_in) > 0 else "transmission"
        axis = -x_in if "Transmission" in component else np.array([-x_in[0], -x_in[1], x_in[2]])
        out[i] = integrate_projected(lambda d: np.maximum(model.brtf(x_in, d), 0.0), side, axis=axis, **kw)[0]
    return out


def _xml(model: TwoStageModel, matrices: dict[str, np.ndarray], source: str) -> str:
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    P = kb.patches()
    blocks = []
    for r in range(kb.RING_NPHI.size):
        blocks.append(
            "\t\t\t<AngleBasisBlock>\n"
            f"\t\t\t\t<Theta>{kb.RING_THETA_DEG[r]:g}</Theta>\n"
            f"\t\t\t\t<nPhis>{kb.RING_NPHI[r]}</nPhis>\n"
            "\t\t\t\t<ThetaBounds>\n"
            f"\t\t\t\t\t<LowerTheta>{kb.RING_LOWER_DEG[r]:g}</LowerTheta>\n"
            f"\t\t\t\t\t<UpperTheta>{kb.RING_UPPER_DEG[r]:g}</UpperTheta>\n"
            "\t\t\t\t</ThetaBounds>\n"
            "\t\t\t</AngleBasisBlock>\n")
    data = []
    for comp, m in matrices.items():
        rows = "\n".join("\t" + ", ".join(f"{v:.6e}" for v in row) for row in m)
        data.append(
            "\t<WavelengthData>\n"
            "\t\t<LayerNumber>System</LayerNumber>\n"
            "\t\t<Wavelength unit=\"Integral\">Visible</Wavelength>\n"
            "\t\t<SourceSpectrum>CIE Illuminant D65 1nm.ssp</SourceSpectrum>\n"
            "\t\t<DetectorSpectrum>ASTM E308 1931 Y.dsp</DetectorSpectrum>\n"
            "\t\t<WavelengthDataBlock>\n"
            f"\t\t\t<WavelengthDataDirection>{comp}</WavelengthDataDirection>\n"
            f"\t\t\t<ColumnAngleBasis>{kb.BASIS_NAME}</ColumnAngleBasis>\n"
            f"\t\t\t<RowAngleBasis>{kb.BASIS_NAME}</RowAngleBasis>\n"
            "\t\t\t<ScatteringDataType>BTDF</ScatteringDataType>\n"
            "\t\t\t<ScatteringData>\n"
            f"{rows}\n"
            "\t\t\t</ScatteringData>\n"
            "\t\t</WavelengthDataBlock>\n"
            "\t</WavelengthData>\n")
    comment = (f"Generated by gonio {gonio.__version__} (gonio.export.klems_xml){' from ' + source if source else ''}, "
               f"{now}. BTDF in 1/sr, rows outgoing, columns incident; measured (lit) side = WINDOW front = outside.")
    return (
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        f"<!-- {escape(comment).replace('--', '- -')} -->\n"
        "<WindowElement xmlns=\"http://windows.lbl.gov\" xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
        "xsi:schemaLocation=\"http://windows.lbl.gov/BSDF-v1.4.xsd\">\n"
        "<WindowElementType>System</WindowElementType>\n"
        "<FileType>BSDF</FileType>\n"
        "<Optical>\n<Layer>\n"
        "\t<Material>\n"
        f"\t\t<Name>{escape(model.sample_name or 'gonio sample')}</Name>\n"
        "\t\t<Manufacturer>open goniophotometer (gonio)</Manufacturer>\n"
        "\t\t<DeviceType>Other</DeviceType>\n"
        "\t</Material>\n"
        "\t<DataDefinition>\n"
        "\t\t<IncidentDataStructure>Columns</IncidentDataStructure>\n"
        "\t\t<AngleBasis>\n"
        f"\t\t\t<AngleBasisName>{kb.BASIS_NAME}</AngleBasisName>\n"
        + "".join(blocks) +
        "\t\t</AngleBasis>\n"
        "\t</DataDefinition>\n"
        + "".join(data) +
        "</Layer>\n</Optical>\n</WindowElement>\n")


def write_klems_xml(model: TwoStageModel, path, *, n_sub: int = 8, n_incident: int = 3,
                    include_back_transmission: bool = False, source: str = "") -> KlemsExport:
    """Write the Klems BSDF XML of `model` to `path` (see the module docstring)."""
    comps = []
    if model.transmission is not None:
        comps.append("Transmission Front")
    if model.reflection is not None:
        comps.append("Reflection Front")
    if include_back_transmission and model.transmission is not None:
        comps.append("Transmission Back")
    matrices, hemi, clipped = {}, {}, {}
    for c in comps:
        m, frac = klems_matrix(model, c, n_sub=n_sub, n_incident=n_incident)
        if not np.all(np.isfinite(m)):
            raise FloatingPointError(f"non-finite Klems matrix for {c}")
        matrices[c], hemi[c], clipped[c] = m, hemispherical_sums(m), frac
    path = pathlib.Path(path) if path is not None else None
    if path is not None:
        path.write_text(_xml(model, matrices, source))
    return KlemsExport(path=path, matrices=matrices, hemispherical=hemi, clipped_fraction=clipped,
                       n_sub=n_sub, n_incident=n_incident)
