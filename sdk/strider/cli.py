"""The strider command line: submit and inspect jobs, download results, run the service."""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
from pathlib import Path

from strider.client import Client
from strider.errors import StriderError, WaitTimeout


class UsageError(Exception):
    """Bad input on the command line (exit status 2), found before any request."""


SERVICE_COMMANDS = ("serve", "worker")
SERVICE_HINT = ("the Strider service is not installed in this environment; install it "
                "(pip install -e . in the repository root) to use 'strider {cmd}'")


def _print_json(data) -> None:
    print(json.dumps(data, indent=2, sort_keys=True))


def _progress_text(job: dict) -> str:
    prog = job.get("progress") or {}
    if prog.get("iteration") is not None:
        text = f"it {prog['iteration']}"
    elif prog.get("update") is not None:   # a pi2 job
        text = f"update {prog['update']}"
    elif prog.get("stage") is not None:    # a recipe run in stages
        return f"stage {prog.get('stage_index', 0) + 1}/{prog.get('stages', '?')}: {prog['stage']}"
    else:
        return ""
    if prog.get("residual") is not None:
        text += f" res {prog['residual']:.2e}"
    if prog.get("cost") is not None:
        text += f" cost {prog['cost']:.3e}"
    return text


def read_spec(source: str) -> dict:
    """The job spec in file ``source`` ("-": standard input); UsageError if unreadable."""
    where = "standard input" if source == "-" else source
    try:
        text = sys.stdin.read() if source == "-" else Path(source).read_text(encoding="utf-8-sig")
        return json.loads(text.removeprefix("\ufeff"), parse_constant=_no_constant)
    except OSError as exc:
        raise UsageError(f"cannot read the spec file {where}: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, ValueError) as exc:     # JSONDecodeError is a ValueError
        raise UsageError(f"the spec in {where} is not JSON: {exc}") from None


def _no_constant(name: str):
    """Python's json reads NaN and Infinity, which JSON has not (nor can a request carry)."""
    raise ValueError(f"{name} is not a JSON number")


def cmd_submit(client: Client, args) -> int:
    return _submitted(client.submit(read_spec(args.spec)), args)


def _submitted(job, args) -> int:
    """Print the job's id, then with --wait its result; Ctrl-C stops the waiting, not the job."""
    try:
        print(job.id, flush=True)
        if not args.wait:
            return 0
        job.wait(progress=not args.quiet, timeout=args.timeout)
    except KeyboardInterrupt:
        print(f"\nstopped waiting; job {job.id} goes on (strider cancel {job.id} stops it)",
              file=sys.stderr)
        return 130
    _print_json(job.result)
    return 0


def cmd_experiment(client: Client, args) -> int:
    """``strider experiment NAME key=value ...``: values are JSON (numbers) or plain strings."""
    if args.name is None:
        for e in client.experiments():
            print(f"{e['name']}: {e['description']}")
        return 0
    params = {}
    for item in args.params:
        key, sep, raw = item.partition("=")
        if not sep:
            print(f"error: parameter '{item}' must be key=value", file=sys.stderr)
            return 2
        try:
            params[key] = json.loads(raw, parse_constant=_no_constant)
        except ValueError as exc:
            if raw.strip() in ("NaN", "Infinity", "-Infinity"):
                raise UsageError(f"parameter '{key}': {exc}") from None
            params[key] = raw
    return _submitted(client.run_experiment(args.name, **params), args)


def _print_table(header: tuple, rows: list[tuple]) -> None:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    for row in [header, *rows]:
        print("  ".join(str(c).ljust(w) for c, w in zip(row, widths)).rstrip())


def cmd_jobs(client: Client, args) -> int:
    jobs = client.jobs(status=args.status, kind=args.kind, limit=args.limit, before=args.before,
                       cursor=args.cursor, view="summary")
    rows = [(j.id, j.data.get("kind", ""), j.data.get("status", ""), _progress_text(j.data),
             str(j.data.get("created_at", ""))) for j in jobs]
    _print_table(("ID", "KIND", "STATUS", "PROGRESS", "CREATED"), rows)
    if jobs.next:
        same = "".join(f" --{name} {value}" for name, value in
                       (("status", args.status), ("kind", args.kind), ("limit", args.limit)) if value)
        print(f"older jobs: strider jobs{same} --cursor {jobs.next}", file=sys.stderr)
    return 0


def cmd_workers(client: Client, args) -> int:
    workers = client.workers()
    if not workers:
        print("no live worker: queued jobs wait until one starts (strider worker)")
        return 0
    rows = [(w["name"], w["state"], w["host"], w["pid"], w["job_id"] or "-", w["beat_at"])
            for w in workers]
    _print_table(("NAME", "STATE", "HOST", "PID", "JOB", "LAST BEAT"), rows)
    return 0


def cmd_show(client: Client, args) -> int:
    _print_json(client.job(args.id).data)
    return 0


def cmd_cancel(client: Client, args) -> int:
    job = client.job(args.id)
    before = job.data.get("status")
    status = job.cancel().data.get("status")
    if status in ("succeeded", "failed") or before == "cancelled":
        print(f"{job.id}: {status} already, nothing to cancel")
    else:               # a queued job is cancelled at once, a running one at its next check
        print(f"{job.id}: {'cancel requested (running)' if status == 'running' else status}")
    return 0


def cmd_delete(client: Client, args) -> int:
    freed = client.job(args.id).delete()
    print(f"{args.id}: deleted ({freed / 1e6:.1f} MB of artifacts freed)")
    return 0


def cmd_download(client: Client, args) -> int:
    import numpy as np

    artifact = client.job(args.id).artifact(args.name)
    fmt = args.format or ("json" if (args.output or "").endswith(".json") else "npy")
    out = args.output or f"{args.id}-{args.name}.{fmt}"
    if fmt == "npy":            # through a buffer: np.save seeks, which a pipe cannot
        buffer = io.BytesIO()
        np.save(buffer, artifact.array)
        data = buffer.getvalue()
    else:
        data = artifact_json(artifact).encode()
    with open(out, "wb") as f:              # the name as given: np.save would append .npy
        f.write(data)
    print(f"{out}: {artifact.array.dtype} {list(artifact.array.shape)} ({fmt})")
    return 0


def artifact_json(artifact) -> str:
    """The artifact as the service's format=json gives it: non-finite values as null (plain
    json.dumps would write NaN, which is not JSON)."""
    import numpy as np

    a = artifact.array
    data = np.where(np.isfinite(a), a, None).tolist() if a.dtype.kind == "f" else a.tolist()
    meta = {k: artifact.meta.get(k) for k in ("name", "dtype", "shape", "attrs")}
    return json.dumps({**meta, "axes": artifact.axes, "data": data}, allow_nan=False)


def cmd_models(client: Client, args) -> int:
    for model in client.models():
        params = ", ".join(f"{p['name']}={json.dumps(p.get('default'))}"
                           for p in model.get("params", []))
        print(f"{model['name']}: state {model.get('state_dim')}, "
              f"action {model.get('action_dim')}  [{params}]")
    for model in client.ddp_models():
        params = ", ".join(f"{k}={json.dumps(v)}" for k, v in model["params"].items())
        print(f"{model['name']} (ddp): state {len(model['states'])}, control "
              f"{len(model['controls'])}, disturbance {len(model['disturbances'])}  [{params}]")
    return 0


def cmd_mjcf(client: Client, args) -> int:
    options = {k: v for k, v in (("floating", args.floating), ("damping", args.damping))
               if v is not None}
    try:
        params = json.loads(args.params) if args.params else None
    except json.JSONDecodeError as exc:
        raise UsageError(f"--params: not JSON ({exc})") from None
    text = client.mjcf(args.name, params, **options)
    if args.output:
        Path(args.output).write_text(text)
        print(f"{args.output}: MJCF of {args.name}")
    else:
        sys.stdout.write(text)
    return 0


def run_service(cmd: str, argv: list[str]) -> int:
    """Hand ``strider serve|worker ...`` to the service package, imported only now."""
    try:
        if cmd == "serve":
            from api.serve import main as service_main
        else:
            from workers.__main__ import main as service_main
    except ModuleNotFoundError as exc:
        if exc.name not in ("api", "api.serve", "workers", "workers.__main__"):
            raise  # the service is there but broken: show the real error
        print(f"error: {SERVICE_HINT.format(cmd=cmd)} ({exc})", file=sys.stderr)
        return 2
    return service_main(argv) or 0


def _service_command(argv: list[str]) -> int | None:
    """The position of ``serve`` or ``worker`` when it is the command (after any of the
    global options --url and --token), else None."""
    i = 0
    while i < len(argv):
        if argv[i] in ("--url", "--token"):
            i += 2
        elif argv[i].startswith(("--url=", "--token=")):
            i += 1
        else:
            return i if argv[i] in SERVICE_COMMANDS else None
    return None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="strider", description=__doc__,
        epilog="exit status: 0 done, 1 refused by the service or the job failed, 2 bad input "
               "on the command line, 3 --wait ran past --timeout, 130 interrupted (Ctrl-C; a job "
               "waited for goes on), 141 the reader of the output left (strider show ID | head)")
    parser.add_argument("--url", help="service address (env STRIDER_URL, "
                        "default http://127.0.0.1:8000)")
    parser.add_argument("--token", help="API token (env STRIDER_API_TOKEN)")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("submit", help="submit a job spec (JSON file, or - for stdin)")
    p.add_argument("spec")
    p.add_argument("--wait", action="store_true", help="wait and print the result summary")
    p.add_argument("--timeout", type=float, help="seconds to wait at most (then exit status 3)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_submit)

    p = sub.add_parser("experiment", help="run a named experiment (no name: list them)")
    p.add_argument("name", nargs="?")
    p.add_argument("params", nargs="*", help="parameters as key=value")
    p.add_argument("--wait", action="store_true", help="wait and print the result summary")
    p.add_argument("--timeout", type=float, help="seconds to wait at most (then exit status 3)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_experiment)

    p = sub.add_parser("jobs", help="list jobs")
    p.add_argument("--status", choices=["queued", "running", "succeeded", "failed", "cancelled"])
    p.add_argument("--kind")
    p.add_argument("--limit", type=int, help="at most this many (the service's default: 100)")
    p.add_argument("--before", metavar="ID", help="only jobs older than this one (the next page)")
    p.add_argument("--cursor", help="the next page of a listing (the cursor it printed)")
    p.set_defaults(func=cmd_jobs)

    p = sub.add_parser("workers", help="list the live workers and the jobs they run")
    p.set_defaults(func=cmd_workers)

    p = sub.add_parser("show", help="print a job as JSON")
    p.add_argument("id")
    p.set_defaults(func=cmd_show)

    p = sub.add_parser("cancel", help="cancel a queued or running job")
    p.add_argument("id")
    p.set_defaults(func=cmd_cancel)

    p = sub.add_parser("delete", help="remove a finished job and its artifacts")
    p.add_argument("id")
    p.set_defaults(func=cmd_delete)

    p = sub.add_parser("download", help="save an artifact as .npy or .json")
    p.add_argument("id")
    p.add_argument("name")
    p.add_argument("-o", "--output", help="file to write, as named (default ID-NAME.FORMAT)")
    p.add_argument("--format", choices=("npy", "json"),
                   help="npy (the default), or json: data, shape, dtype, axes and attrs "
                        "(the default for an output named *.json)")
    p.set_defaults(func=cmd_download)

    p = sub.add_parser("models", help="list the models and their parameters")
    p.set_defaults(func=cmd_models)

    p = sub.add_parser("mjcf", help="write a model (five_link, swing_leg, rabbit) as MJCF")
    p.add_argument("name")
    p.add_argument("-o", "--output", help="file to write (default: standard output)")
    p.add_argument("--params", help='JSON object of parameters, e.g. \'{"thigh_mass": 0.5}\'')
    p.add_argument("--floating", action=argparse.BooleanOptionalAction, default=None,
                   help="rabbit: slide joints x, z before the foot (the 7-DOF model)")
    p.add_argument("--damping", action=argparse.BooleanOptionalAction, default=None,
                   help="rabbit: viscous friction as joint damping (default on)")
    p.set_defaults(func=cmd_mjcf)

    for cmd in SERVICE_COMMANDS:       # listed here; main() hands their arguments on
        sub.add_parser(cmd, add_help=False, help=f"run the service's {cmd} "
                       "(arguments go to it; try --help)")
    return parser


def _drop_stdout() -> None:
    """Point standard output at /dev/null, so that the interpreter's flush at exit meets no
    closed pipe (it would print "Exception ignored ... BrokenPipeError" and exit 120)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):   # a stdout with no file descriptor
        pass


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    service = _service_command(argv)
    if service is not None:
        # handed on as typed: argparse would move an option's value ahead of the option
        return run_service(argv[service], argv[service + 1:])
    args = parser.parse_args(argv)
    try:
        with Client(args.url, args.token) as client:
            status = args.func(client, args)
        sys.stdout.flush()      # here, not at exit: a reader that left is met below
        return status
    except BrokenPipeError:     # strider show ID | head: the reader had what it wanted
        _drop_stdout()
        return 141
    except UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except WaitTimeout as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except (StriderError, OSError) as exc:        # OSError: a download's path
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\ninterrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
