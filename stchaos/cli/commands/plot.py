"""``stchaos plot FILE.h5 --kind kymograph|snapshot -o FILE.png``."""

from pathlib import Path

from stchaos.cli.common import finite_float


def register(sub):
    p = sub.add_parser("plot", help="pictures of a simulation file")
    p.add_argument("file", help="HDF5 file written by 'stchaos simulate'")
    p.add_argument("--kind", choices=("kymograph", "snapshot"), default="kymograph", help="what to draw")
    p.add_argument("--time", type=finite_float, help="time of the snapshot (default: the last frame)")
    p.add_argument("-o", "--output", required=True, metavar="FILE.png",
                   help="the picture; its extension picks the format (.png, .pdf, .svg, ...; none: .png is added)")
    p.set_defaults(func=run)


def output_path(text: str) -> Path:
    """The file a picture named ``text`` goes to: its extension must be a format matplotlib writes; none adds .png.

    Raises
    ------
    InputError
        An extension matplotlib cannot write (the message lists those it can).
    """
    from stchaos.errors import InputError
    from stchaos.plots.backend import supported_formats

    path = Path(text)
    if not path.name:
        raise InputError(f"--output {text!r} names no file; give e.g. --output picture.png")
    if not path.suffix:
        return path.with_name(path.name + ".png")
    formats = supported_formats()
    if path.suffix[1:].lower() not in formats:
        raise InputError(f"--output {text}: matplotlib cannot write {path.suffix!r} files; use one of "
                         f"{', '.join('.' + f for f in sorted(formats))}")
    return path


def run(args) -> int:
    from stchaos import storage
    import stchaos.plots.fields as plots

    out = output_path(args.output)
    storage.check_writable(out)
    data = storage.read_simulation(args.file)
    title = str(data["attrs"].get("scene", "")) or str(data["attrs"].get("system", ""))
    if args.kind == "kymograph":
        plots.kymograph(data, out, title=title)
    else:
        plots.snapshot(data, out, time=args.time, title=title)
    print(out)
    return 0
