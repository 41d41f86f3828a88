"""Images through OpenImageIO (all image I/O of the suite) and colour-science (the sRGB
transfer functions). Writes are atomic (`diskio._atomic`). Both libraries are imported when an
image is read or written, never at import, so the renderers run where only JAX is installed."""

import os

import numpy as np

from ._atomic import publish, temporary_path

INTEGER_FORMATS = ("uint8", "uint16", "int8", "int16")


def colour_science():
    """colour-science, imported once for the suite.

    Its `import colour` also imports `colour.plotting`, which warns (ColourUsageWarning) when
    matplotlib is not installed: a supported install without the [report] extra
    (`[reference,io]`, a user's CI) would print it on every command. The suite does not use
    colour-science's plotting, so that one warning is filtered, here only; any other warning of
    colour-science is kept.

    **Returns:**

    The `colour` module.
    """
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings(
            "ignore", message='"Matplotlib" related API features are not available'
        )
        import colour
    return colour


def write_image(path: str, pixels: np.ndarray, *, channels=None, metadata=None) -> None:
    """Write an image atomically through OpenImageIO; the format follows the extension.

    EXR/HDR get float32 as given (linear); PNG, JPEG and TIFF get 8-bit sRGB (colour-science's
    sRGB encoding of the clipped linear values), except integer arrays, which are written as
    they are (uint8/uint16).

    **Arguments:**

    - `path`: the file to write.
    - `pixels`: (h, w) or (h, w, c) pixels.
    - `channels` (keyword-only): names of the c channels (EXR keeps them, e.g. "error_rad");
      None (default): OpenImageIO's.
    - `metadata` (keyword-only): string attributes for the header (values converted with str);
      None (default): none.

    **Raises:**

    - `ValueError` when OpenImageIO cannot write the format, or when the number of channel
      names is not c.
    - `OSError` when the file cannot be opened or written.
    """
    import OpenImageIO as oiio

    arr = np.asarray(pixels)
    if arr.ndim == 2:
        arr = arr[..., None]
    ext = os.path.splitext(path)[1].lower()
    if ext in (".exr", ".hdr"):
        data, fmt = np.ascontiguousarray(arr, dtype=np.float32), "float"
    elif np.issubdtype(arr.dtype, np.integer):
        fmt = "uint16" if arr.dtype.itemsize > 1 else "uint8"
        data = np.ascontiguousarray(arr.astype(np.uint16 if fmt == "uint16" else np.uint8))
    else:
        enc = srgb_encode(arr)
        data, fmt = np.ascontiguousarray(np.round(enc * 255.0).astype(np.uint8)), "uint8"
    h, w, c = data.shape
    tmp = temporary_path(path)
    try:
        out = oiio.ImageOutput.create(path)
        if out is None:
            raise ValueError(f"OpenImageIO cannot write {path!r}: {oiio.geterror()}")
        spec = oiio.ImageSpec(w, h, c, fmt)
        if channels is not None:
            if len(channels) != c:
                raise ValueError(f"{len(channels)} channel names for {c} channels: {channels!r}.")
            spec.channelnames = tuple(channels)
        for k, v in (metadata or {}).items():
            spec.attribute(k, str(v))
        if not out.open(tmp, spec):
            raise OSError(f"cannot open {tmp!r} for writing: {out.geterror()}")
        ok = out.write_image(data)
        out.close()
        if not ok:
            raise OSError(f"writing {path!r} failed: {out.geterror()}")
        publish(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def read_image(path: str):
    """Read an image file through OpenImageIO.

    **Arguments:**

    - `path`: the image file.

    **Returns:**

    A tuple `(pixels, channel_names, format)`: pixels (height, width, channels) float32 as
    OpenImageIO converts them (integer formats scaled to [0, 1], still sRGB-encoded), the file's
    channel names (a list of str) and its pixel format (a str, e.g. "uint8", "half").

    **Raises:**

    - `ValueError` naming the path and OpenImageIO's reason for a missing or unreadable file.
    """
    import OpenImageIO as oiio

    if not os.path.isfile(path):
        raise ValueError(f"no such image file {path!r}.")
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise ValueError(f"OpenImageIO cannot read {path!r}: {oiio.geterror()}")
    try:
        spec = inp.spec()
        pixels = inp.read_image(0, 0, 0, spec.nchannels, "float")
        fmt, names = str(spec.format), list(spec.channelnames)
    finally:
        inp.close()
    if pixels is None:
        raise ValueError(f"could not decode {path!r}: {oiio.geterror()}")
    arr = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    return arr, names, fmt


def srgb_decode(encoded) -> np.ndarray:
    """sRGB-encoded values in [0, 1] -> linear (IEC 61966-2-1, colour-science).

    **Arguments:**

    - `encoded`: encoded values, any shape.

    **Returns:**

    The linear values, a numpy array of the same shape.
    """
    colour = colour_science()
    return colour.cctf_decoding(np.asarray(encoded), function="sRGB")


def srgb_encode(linear) -> np.ndarray:
    """Linear values -> sRGB encoding of the values clipped to [0, 1] (colour-science).

    **Arguments:**

    - `linear`: linear values, any shape.

    **Returns:**

    The encoded values in [0, 1], a float64 numpy array of the same shape.
    """
    colour = colour_science()
    return colour.cctf_encoding(np.clip(np.asarray(linear, np.float64), 0.0, 1.0), function="sRGB")


def tone_map(linear, exposure_ev=0.0) -> np.ndarray:
    """Tone map linear sRGB to display-linear values in [0, 1] for high-dynamic-range renders.

    For a frequency-shifted sky, whose beaming scales intensity by g^4: scaled by
    2^exposure_ev, then Reinhard's L/(1 + L) on the luminance L (sRGB's Y row, colour-science),
    the colour scaled by 1/(1 + L) so that its chromaticity stays, negative (out-of-gamut)
    components clipped to 0 and the result to 1. `fastpath.display` applies the same map in
    float32 (`fastpath._shift`).

    **Arguments:**

    - `linear`: (..., 3) linear sRGB.
    - `exposure_ev`: the exposure in stops (default 0.0).

    **Returns:**

    (..., 3) float64 numpy array in [0, 1].
    """
    colour = colour_science()

    rgb = np.asarray(linear, np.float64) * 2.0**exposure_ev
    y = np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_RGB_to_XYZ, np.float64)[1]
    L = np.maximum(np.einsum("...i,i->...", rgb, y), 0.0)
    return np.clip(rgb / (1.0 + L)[..., None], 0.0, 1.0)
