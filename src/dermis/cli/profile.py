"""``dermis profile``: a skin's diffuse reflectance and diffusion kernels against its Monte-Carlo walk."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import err, guarded, out
from ..errors import DermisError


@guarded
def profile(
    medium: Annotated[str, typer.Option("--medium", help="skin coefficients of Jensen et al. 2001: skin1 | skin2")] = "skin1",
    as_json: Annotated[bool, typer.Option("--json", help="machine-readable output")] = False,
    plot_path: Annotated[Optional[Path], typer.Option("--plot", help="draw r R(r) of each kernel against the "
                                                                     "Monte-Carlo one to this PNG")] = None,
):
    """Rd of each reflectance model and of the Monte-Carlo walk, each kernel's profile error, the 50/90/99 % radii."""
    from ..optics.kernels import KERNELS, plot, report
    from ..optics.medium import MEDIA
    from ..optics.random_walk import PROFILE_RANGE_MM

    if medium not in MEDIA:
        raise DermisError(f"--medium '{medium[:60]}': choose {' or '.join(MEDIA)}")
    if plot_path is not None:
        from ..output import check_output_path

        if plot_path.suffix.lower() != ".png":
            raise DermisError(f"--plot {plot_path}: the plot is a .png file")
        check_output_path(plot_path)
    data = report(medium)
    if plot_path is not None:
        plot(data, plot_path)
        err.print(f"wrote {plot_path}", soft_wrap=True, markup=False)
    if as_json:
        out.print(json.dumps(data, indent=2), markup=False, soft_wrap=True)
        return
    from rich.table import Table

    mc = data["monte_carlo"]
    channels = data["channels"]
    models = list(data["rd_models"])
    rd = Table(title=f"{medium}: total diffuse reflectance Rd, eta {data['eta']:g}", title_justify="left",
               caption=f"(relative error against the Monte-Carlo walk, {mc['photons_per_channel']:,} photons per channel)",
               caption_justify="left")
    rd.add_column("model")
    for ch in channels:
        rd.add_column(ch["channel"].upper(), justify="right")
    rd.add_row("Monte Carlo", *(f"{ch['rd']['monte_carlo']:.4f} ± {ch['rd']['monte_carlo_se']:.4f}" for ch in channels))
    for m in models:
        label = m + (" (real-time albedo)" if m == data["realtime_model"] else "")
        rd.add_row(label, *(f"{ch['rd'][m]:.4f} ({ch['rd_relative_error'][m] * 100:+.1f} %)" for ch in channels))
    out.print(rd)

    lo, hi = PROFILE_RANGE_MM
    kernels = Table(title=f"profile error against the Monte-Carlo R(r), {lo:g}-{hi:g} mm", title_justify="left",
                    caption="energy weighted: sum |E - E_MC| / sum E_MC over the annuli", caption_justify="left",
                    min_width=66)
    kernels.add_column("kernel")
    for ch in channels:
        kernels.add_column(ch["channel"].upper(), justify="right")
    for k in KERNELS:
        kernels.add_row(k, *(f"{ch['profile_error'][k] * 100:.1f} %" for ch in channels))
    out.print(kernels)

    radii = Table(title="radii holding 50 / 90 / 99 % of the reflected energy, mm", title_justify="left")
    radii.add_column("profile")
    for ch in channels:
        radii.add_column(ch["channel"].upper(), justify="right")

    def r3(values):
        return " / ".join("-" if values[p] is None else f"{values[p]:.2f}" for p in ("50%", "90%", "99%"))

    for k in ("monte_carlo", *KERNELS):
        radii.add_row(k.replace("_", " "), *(r3(ch["energy_radii_mm"][k]) for ch in channels))
    out.print(radii)
    out.print("Burley: searchlight fit, A = the transport Rd, d = l / s(A), l = 1/sigma_t': "
              + ", ".join(f"{ch['channel'].upper()} d {ch['burley']['d_mm']:.3f} mm (fitted {ch['burley']['fitted_d_mm']:.3f})"
                          for ch in channels), soft_wrap=True, markup=False)
    g = data["gaussians"]
    out.print("Gaussians: variances (mm^2) " + ", ".join(f"{v:.4g}" for v in g["variances_mm2"]), soft_wrap=True,
              markup=False)
