"""``stchaos scenes``: list the named scenes."""

import json


def register(sub):
    p = sub.add_parser("scenes", help="list the named scenes")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from stchaos.models.scenes import load_scene, scene_names

    scenes = {name: load_scene(name) for name in scene_names()}
    if args.json:
        print(json.dumps({name: {"description": s.description, "system": s.system.name,
                                 "parameters": s.system.values, "numerics": s.numerics}
                          for name, s in scenes.items()}))
        return 0
    for name, s in scenes.items():
        print(f"{name:12s} {s.description}")
    return 0
