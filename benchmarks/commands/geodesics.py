"""`geodesics [--r-obs R] [--psi-deg A,B,...]`: the thesis's Fig. 4.2, the schemes' errors
along typical geodesics."""

HELP = "scheme errors along typical geodesics (Fig. 4.2)"


def arguments(p):
    p.add_argument("--out", default="reports/out/geodesics")
    p.add_argument("--r-obs", type=float, default=4.0)
    p.add_argument("--r-sphere", type=float, default=50.0)
    p.add_argument(
        "--psi-deg",
        default="30,34.5,60,120",
        help="angles to the direction of centre (deg); 34.5 winds near the edge",
    )
    p.add_argument("--max-phi-pi", type=float, default=6.0, help="phi range in units of pi")
    p.add_argument("--no-progress", dest="progress", action="store_false")


def run(args) -> int:
    from ._geodesics import run as geodesics

    return geodesics(args)
