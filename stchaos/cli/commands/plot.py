"""``stchaos plot FILE.h5 --kind kymograph|snapshot -o FILE.png``."""

from stchaos.cli.common import finite_float


def register(sub):
    p = sub.add_parser("plot", help="pictures of a simulation file")
    p.add_argument("file", help="HDF5 file written by 'stchaos simulate'")
    p.add_argument("--kind", choices=("kymograph", "snapshot"), default="kymograph")
    p.add_argument("--time", type=finite_float, help="time of the snapshot (default: the last frame)")
    p.add_argument("-o", "--output", required=True, metavar="FILE.png")
    p.set_defaults(func=run)


def run(args) -> int:
    from stchaos import storage
    import stchaos.plots.fields as plots

    storage.check_writable(args.output)
    data = storage.read_simulation(args.file)
    title = str(data["attrs"].get("scene", "")) or str(data["attrs"].get("system", ""))
    if args.kind == "kymograph":
        plots.kymograph(data, args.output, title=title)
    else:
        plots.snapshot(data, args.output, time=args.time, title=title)
    print(args.output)
    return 0
