"""Everything the suite writes to disk, and reads back: atomic files (strict JSON, CSV, text,
bytes), images through OpenImageIO with colour-science's sRGB transfer functions, the files of
one render and the status legend, and the provenance every JSON result records.

Imports only numpy and the standard library (OpenImageIO, colour-science and JAX when a
function needs them), so it sits below every other package of the suite."""

from ._atomic import check_out_dir as check_out_dir
from ._atomic import write_bytes as write_bytes
from ._atomic import write_csv as write_csv
from ._atomic import write_json as write_json
from ._atomic import write_text as write_text
from ._image import INTEGER_FORMATS as INTEGER_FORMATS
from ._image import colour_science as colour_science
from ._image import read_image as read_image
from ._image import srgb_decode as srgb_decode
from ._image import srgb_encode as srgb_encode
from ._image import tone_map as tone_map
from ._image import write_image as write_image
from ._provenance import cpu_description as cpu_description
from ._provenance import provenance as provenance
from ._render_files import IMAGE_FILES as IMAGE_FILES
from ._render_files import STATUS_COLOURS as STATUS_COLOURS
from ._render_files import status_image as status_image
from ._render_files import write_render as write_render
