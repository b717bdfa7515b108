"""``cmtools modes``: natural frequencies, damping, mode labels and energy shares of a drivetrain."""

from __future__ import annotations

from cmtools.cli._common import add_drivetrain_argument

SEED001 = ("1M-R1", "2M-R1", "3M-R1", "3M-R2", "4M-R2", "4M-R3", "5M-R3")
MODELS = ("torsional", "torsional-lateral", "seed000") + tuple(f"seed001:{n}" for n in SEED001)


def register(sub) -> None:
    p = sub.add_parser(
        "modes", help="natural frequencies, damping and modal energy of a drivetrain model",
        description="Modal analysis of the drivetrain's dynamic model: undamped and damped "
                    "natural frequencies (Hz), damping ratios, a label per mode and the "
                    "kinetic-energy share of every component and strain-energy share of every "
                    "spring (%).")
    add_drivetrain_argument(p, required=False)
    p.add_argument("--model", choices=MODELS, default="torsional", metavar="MODEL",
                   help="torsional (rotations only, default), torsional-lateral (seed 003, "
                        "planets lumped in phase), seed001:<1M-R1|2M-R1|3M-R1|3M-R2|4M-R2|4M-R3|"
                        "5M-R3> (NREL 5-MW state-space family, implied parameters) or seed000 "
                        "(power-split drivetrain, assumed parameters; --kh sets K_H); the "
                        "state-space models need no --drivetrain")
    p.add_argument("--kh", type=float, default=None, metavar="NM_PER_RAD",
                   help="seed000 only: main-shaft stiffness K_H (N m/rad)")
    p.add_argument("--planets", choices=("individual", "lumped"), default=None,
                   help="planets as individual DOFs or lumped in phase (default: individual "
                        "for torsional, lumped for torsional-lateral)")
    p.add_argument("--mesh-radius", choices=("base", "pitch"), default="base",
                   help="mesh springs on base radii (line of action, default) or pitch radii")
    p.add_argument("--rotor", choices=("single", "split"), default="single",
                   help="rotor as one body or hub + blades (needs the split-rotor parameters)")
    p.add_argument("--clamp-generator", action="store_true", help="hold the generator fixed")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.set_defaults(func=run)


def run(args) -> int:
    import json
    import sys

    from cmtools.cli._common import print_frame
    from cmtools.drivetrain import load_drivetrain
    from cmtools.dynamics import drivetrain_model, modes

    from cmtools.errors import InputError

    if args.model.startswith("seed"):
        return _state_space(args)
    if args.drivetrain is None:
        raise InputError(f"--drivetrain: required for the {args.model} model")
    dt = load_drivetrain(args.drivetrain)
    lateral = args.model == "torsional-lateral"
    planets = args.planets or ("lumped" if lateral else "individual")
    model = drivetrain_model(dt, lateral=lateral, planets=planets, mesh_radius=args.mesh_radius,
                             rotor=args.rotor,
                             generator_clamped=True if args.clamp_generator else None)
    res = modes(model)
    if args.format == "json":
        json.dump(res.to_records(), sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    frame = res.to_frame()
    frame["damping_ratio"] = frame["damping_ratio"].map(
        lambda v: "rigid" if v != v else f"{v:.4f}")
    print(f"# {model.name}: {model.n_dof} DOFs; damping: {model.damping_source}")
    print_frame(frame[["mode", "frequency_hz", "damped_frequency_hz", "damping_ratio", "label"]],
                "table", float_format="{:.4f}")
    return 0


def _state_space(args) -> int:
    import json
    import sys

    import pandas as pd

    from cmtools.cli._common import print_frame

    if args.model == "seed000":
        from cmtools.dynamics.powersplit import power_split_model

        from cmtools.cli._common import option_names

        with option_names({"K_H": "--kh"}):
            ss = power_split_model(K_H=args.kh)
    else:
        from cmtools.dynamics.nrel5mw import nrel5mw_model

        ss = nrel5mw_model(args.model.split(":", 1)[1])
    rows = ss.to_records()
    if args.format == "json":
        json.dump(rows, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    print(f"# {ss.name}: state-space model of order {ss.order}; states {', '.join(ss.states)}")
    frame = pd.DataFrame(rows)[["mode", "pole_re", "pole_im", "frequency_hz", "damping_ratio",
                                "label"]]
    print_frame(frame, "table", float_format="{:.6g}")
    return 0
