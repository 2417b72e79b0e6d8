#!/usr/bin/env python3
"""Feeds OpenPose JSON lines (docs/formats.md "Keypoint streams") made from the
bundled sample into `plcr video --keypoints -` and measures, per frame, the
time from writing its line to its last CSV row appearing in the run's
temporary trajectories.csv (flushed per frame); or, for the soak, peak RSS
and frames per second over the run.

  stream_feed.py latency PLCR --people N --frames F --fps R [--threads T]
  stream_feed.py soak PLCR --frames F [--interval S] [--method M] [--no-bvh] [--adversarial]

People beyond the first are the sample's person at other frames, moved
sideways (they do not overlap). Frame i of the stream is sample frame
i mod 150 (the soak repeats the clip).

--adversarial: every line is a detection with one joint (MidHip), a whole
person somewhere new (a 16 x 9 grid of small people on 1280x720, visited
in turn: 144 places, more than the stitching gap), frame numbers that jump
(40 frames every 7th line) and, every 1000th line, a frame number 5,000,000
beyond the span a stream may have without --video. Printed per interval:
the lines sent, the CSV rows, plcr's RSS, its open files (/proc/PID/fd) and
the files in --out.
"""
import argparse, glob, json, os, subprocess, sys, tempfile, threading, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SAMPLE = os.path.join(ROOT, "samples", "cmu_13_30", "openpose")


def sample_people():
    files = sorted(glob.glob(os.path.join(SAMPLE, "*_keypoints.json")))
    return [json.load(open(f))["people"][0] for f in files]


def shifted(person, dx, scale):
    p = dict(person)
    kp = list(person["pose_keypoints_2d"])
    for k in range(0, len(kp), 3):
        if kp[k + 2] > 0:
            kp[k] = kp[k] * scale + dx
            kp[k + 1] = kp[k + 1] * scale + 120
    p["pose_keypoints_2d"] = kp
    return p


def make_line(people, i, n_people):
    n = len(people)
    if n_people == 1:
        ps = [people[i % n]]
    else:  # five people side by side at 0.4x size on a 1280x720 canvas
        ps = [shifted(people[(i + 30 * k) % n], 250 * k - 100, 0.4) for k in range(n_people)]
    return json.dumps({"frame": i, "people": ps}, separators=(",", ":")) + "\n"


def adversarial_line(people, i, frame):
    """Line i of the adversarial stream at frame number `frame`."""
    n = len(people)
    cell = i % 144
    person = shifted(people[i % n], 80 * (cell % 16) - 20, 0.15)
    kp = person["pose_keypoints_2d"]
    for k in range(0, len(kp), 3):
        if kp[k + 2] > 0:
            kp[k + 1] = kp[k + 1] - 120 + 80 * (cell // 16)
    mid_hip = {"pose_keypoints_2d": [0.0] * 75}
    mid_hip["pose_keypoints_2d"][24:27] = [300.0 + i % 50, 200.0, 0.9]
    return json.dumps({"frame": frame, "people": [mid_hip, person]}, separators=(",", ":")) + "\n"


def adversarial_frames(count):
    """The frame numbers: +1, +41 every 7th line, 5,000,000 + i every 1000th."""
    frame = 0
    for i in range(count):
        if i % 1000 == 999:
            yield i, 5_000_000 + i
            continue
        yield i, frame
        frame += 41 if i % 7 == 6 else 1


def open_files(pid):
    try:
        return len(os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        return 0


def soak_adversarial(a):
    people = sample_people()
    out = tempfile.mkdtemp(prefix="plcr-soak-adv-")
    extra = ["--canvas", "1280x720", "--method", a.method] + (["--no-bvh"] if a.no_bvh else [])
    proc = start(a.plcr, out, extra)
    sent = [0]

    def writer():
        try:
            for i, frame in adversarial_frames(a.frames):
                proc.stdin.write(adversarial_line(people, i, frame).encode())
                sent[0] = i + 1
            proc.stdin.close()
        except BrokenPipeError:
            pass

    w = threading.Thread(target=writer)
    w.start()
    csv = find_csv(out, proc)
    t0 = time.monotonic()
    f = open(csv, "rb")
    rows = -1
    peak_rss = peak_fds = peak_files = 0
    print("elapsed_s  lines_sent  csv_rows   rss_kb  open_fds  out_files")
    while True:
        done = proc.poll() is not None
        rows += f.read().count(b"\n")
        rss, fds, files = rss_kb(proc.pid), open_files(proc.pid), len(os.listdir(out))
        if not done:
            peak_rss, peak_fds, peak_files = max(peak_rss, rss), max(peak_fds, fds), max(peak_files, files)
            print(f"{time.monotonic() - t0:9.1f}  {sent[0]:10d}  {rows:8d}  {rss:7d}  {fds:8d}  {files:9d}", flush=True)
        if done:
            break
        time.sleep(a.interval)
    w.join()
    summary = json.load(open(os.path.join(out, "summary.json")))
    st, tr = summary["input"]["stream"], summary["tracking"]
    outputs = sorted(os.listdir(out))
    if summary["status"] == "failed":
        print(f"status failed  error {summary.get('error')}")
    print(f"status {summary['status']}  lines {st['lines']}  skipped {st['skipped']}  keypoint_frames "
          f"{summary['input']['keypoint_frames']}  detections {summary['input']['detections']}  tracks {tr['tracks']}  "
          f"poor {tr.get('poor_detections', '-')}  capped {tr.get('capped_detections', '-')}  BVH files "
          f"{sum(1 for n in outputs if n.endswith('.bvh'))}  files in --out {len(outputs)}  summary.json "
          f"{os.path.getsize(os.path.join(out, 'summary.json'))} bytes  wall {time.monotonic() - t0:.1f} s  "
          f"sampled peaks: RSS {peak_rss} kB, open files {peak_fds}, files in --out {peak_files}")
    subprocess.run(["rm", "-rf", out])


def start(plcr, out, extra):
    cmd = [plcr, "video", "--keypoints", "-", "--no-video", "--out", out, "--quiet", "--idle-timeout", "0"] + extra
    return subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def find_csv(out, proc):
    while True:
        found = glob.glob(os.path.join(out, "trajectories.csv.tmp-*"))
        if found:
            return found[0]
        if proc.poll() is not None:
            sys.exit("plcr ended before writing: " + proc.stderr.read().decode())
        time.sleep(0.001)


def quantile(v, q):
    v = sorted(v)
    r = q * (len(v) - 1)
    lo = int(r)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (r - lo) * (v[hi] - v[lo])


def latency(a):
    people = sample_people()
    out = tempfile.mkdtemp(prefix="plcr-latency-")
    extra = ["--canvas", "640x480" if a.people == 1 else "1280x720", "--no-bvh"]
    if a.threads:
        extra += ["--threads", str(a.threads)]
    proc = start(a.plcr, out, extra)
    sent = {}
    arrived = {}
    rows_per_frame = 18 * a.people

    def writer():
        t0 = time.monotonic()
        for i in range(a.frames):
            due = t0 + i / a.fps
            now = time.monotonic()
            if due > now:
                time.sleep(due - now)
            line = make_line(people, i, a.people).encode()
            sent[i] = time.monotonic()
            proc.stdin.write(line)
            proc.stdin.flush()
        proc.stdin.close()

    w = threading.Thread(target=writer)
    w.start()
    csv = find_csv(out, proc)
    counts = {}
    buf = b""
    with open(csv, "rb") as f:
        while len(arrived) < a.frames:
            chunk = f.read()
            if not chunk:
                if proc.poll() is not None and not chunk:
                    break
                time.sleep(0.0005)
                continue
            now = time.monotonic()
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for line in lines:
                if line.startswith(b"frame"):
                    continue  # the header
                frame = int(line.split(b",", 1)[0])
                counts[frame] = counts.get(frame, 0) + 1
                if counts[frame] == rows_per_frame:
                    arrived[frame] = now
    w.join()
    _, _, usage = os.wait4(proc.pid, 0)
    cpu_ms = 1000 * (usage.ru_utime + usage.ru_stime) / a.frames
    lat = [1000 * (arrived[i] - sent[i]) for i in arrived]
    # --frame world (the default): the rows wait for the floor, estimated from
    # the first --ground-frames 60 poses (all people together), then go per frame.
    floor_frames = -(-60 // a.people)
    after = [1000 * (arrived[i] - sent[i]) for i in arrived if i >= floor_frames]
    print(f"people {a.people}  frames {a.frames}  fps {a.fps:g}  frames with all rows {len(arrived)}  "
          f"latency ms: median {quantile(lat, 0.5):.1f}  p95 {quantile(lat, 0.95):.1f}  max {max(lat):.1f}  "
          f"after the floor's first {floor_frames} frames: median {quantile(after, 0.5):.1f}  "
          f"p95 {quantile(after, 0.95):.1f}  max {max(after):.1f}  "
          f"plcr CPU {cpu_ms:.1f} ms/frame  load average {os.getloadavg()[0]:.1f}")
    subprocess.run(["rm", "-rf", out])


def rss_kb(pid):
    try:
        for line in open(f"/proc/{pid}/status"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return 0
    return 0


def cpu_seconds(pid):
    """user + system CPU time of the process so far (/proc/PID/stat)."""
    try:
        fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError):
        return None


def soak(a):
    people = sample_people()
    out = tempfile.mkdtemp(prefix="plcr-soak-")
    extra = ["--canvas", "640x480", "--method", a.method] + (["--no-bvh"] if a.no_bvh else [])
    proc = start(a.plcr, out, extra)

    def writer():
        for i in range(a.frames):
            proc.stdin.write(make_line(people, i, 1).encode())
        proc.stdin.close()

    w = threading.Thread(target=writer)
    w.start()
    csv = find_csv(out, proc)
    t0 = time.monotonic()
    last_t, last_rows, peak = t0, 0, 0
    print("elapsed_s  frames_done  frames_per_s  cpu_ms_per_frame  rss_kb   (the last two over the interval)")
    last_cpu = 0.0
    f = open(csv, "rb")  # read on as it grows (still readable once renamed)
    rows = -1  # the header
    while proc.poll() is None:
        time.sleep(a.interval)
        now = time.monotonic()
        rows += f.read().count(b"\n")
        rss = rss_kb(proc.pid)
        cpu = cpu_seconds(proc.pid)
        peak = max(peak, rss)
        frames = rows // 18
        if cpu is None or frames == last_rows:
            break  # ended
        print(f"{now - t0:9.1f}  {frames:11d}  {(frames - last_rows) / (now - last_t):12.1f}  "
              f"{1000 * (cpu - last_cpu) / (frames - last_rows):16.3f}  {rss:6d}", flush=True)
        last_t, last_rows, last_cpu = now, frames, cpu
    w.join()
    proc.wait()
    final = os.path.join(out, "trajectories.csv")
    rows = sum(1 for _ in open(final, "rb")) - 1
    summary = json.load(open(os.path.join(out, "summary.json")))
    print(f"status {summary['status']}  frames {summary['timing']['frames']}  csv rows {rows} "
          f"(= {rows / 18:.0f} frames x 18 joints)  every frame: {rows == 18 * a.frames}  "
          f"wall {time.monotonic() - t0:.1f} s  sampled peak RSS {peak} kB")
    for name in sorted(os.listdir(out)):
        if name.startswith("track_") and name.endswith(".bvh"):
            header, motion_lines, in_motion = None, 0, False
            with open(os.path.join(out, name), "rb") as f:
                for line in f:
                    if in_motion:
                        motion_lines += 1
                    elif line.startswith(b"Frames:"):
                        header = int(line.split()[1])
                    elif line.startswith(b"Frame Time:"):
                        in_motion = True
            print(f"{name}: Frames: {header}, motion lines {motion_lines}")
    subprocess.run(["rm", "-rf", out])


def main():
    p = argparse.ArgumentParser()
    p.add_argument("mode", choices=["latency", "soak"])
    p.add_argument("plcr")
    p.add_argument("--people", type=int, default=1)
    p.add_argument("--frames", type=int, default=300)
    p.add_argument("--fps", type=float, default=30)
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--interval", type=float, default=10)
    p.add_argument("--no-bvh", action="store_true")
    p.add_argument("--method", default="default")
    p.add_argument("--adversarial", action="store_true")
    a = p.parse_args()
    if a.mode == "latency":
        latency(a)
    elif a.adversarial:
        soak_adversarial(a)
    else:
        soak(a)


if __name__ == "__main__":
    main()
