#!/bin/bash
# `mograd live` end to end on 127.0.0.1, as a user runs it: a recorded take replayed as
# Live Link Face packets (mograd live --replay) through `mograd live --model ... --record`
# to a sink that stands for Unreal (a Python decoder written from the published layout,
# not mograd's). Checks that
#   - the forwarded frames equal `mograd clean` of the same take, bit for bit, every one of
#     the 61 values (the model's channels cleaned, the others as captured), with the
#     subject, device id and frame times sent;
#   - the raw recording holds the take's values and timecodes, the cleaned one holds
#     `mograd clean`'s, and `mograd import` reads both;
#   - SIGTERM ends the session with exit 0 and a summary of what went through;
#   - `kill -9` in the middle of a take leaves recordings of whole rows that import reads,
#     short of what was sent by at most about a second (rows are written once a second).
# Usage: live_e2e.sh MOGRAD WORK_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
mograd=$1 work=$2
rm -rf "$work" && mkdir -p "$work/rec" && cd "$work"
fail() { echo "FAIL: $*" >&2; cat live.err >&2 2>/dev/null || true; exit 1; }
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT

source "$here/../support/stream_take.sh"  # make_stream_take
make_stream_take "$mograd"
"$mograd" clean --model model.h5 --in take.csv --out clean.csv > /dev/null

# Two free loopback ports: the relay's and the sink's.
read -r relay_port sink_port < <(python3 -c '
import socket
s = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')

# The sink: decodes each datagram as PyLiveLinkFace does (struct '<i' version, 37 bytes of
# id, '!i' name length, '!if2ib', '!61f'), writes one JSON line per frame, stops after 2 s
# of silence once frames have come (or after 60 s).
cat > sink.py <<'PY'
import json, socket, struct, sys, time
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", int(sys.argv[1])))
s.settimeout(0.2)
out = open(sys.argv[2], "w")
got, last, start = 0, None, time.time()
open(sys.argv[2] + ".ready", "w").close()
while time.time() - start < 60 and not (last and time.time() - last > 2):
    try:
        d = s.recv(2048)
    except socket.timeout:
        continue
    last = time.time()
    version = d[0]
    n = struct.unpack("!I", d[1:5])[0]
    device = d[5:5 + n].decode()
    m = struct.unpack("!i", d[5 + n:9 + n])[0]
    name = d[9 + n:9 + n + m].decode()
    at = 9 + n + m
    frame, sub, num, den, count = struct.unpack("!if2ib", d[at:at + 17])
    values = struct.unpack("!61f", d[at + 17:])
    assert version == 6 and count == 61 and len(d) == at + 17 + 244
    out.write(json.dumps({"device": device, "subject": name, "frame": frame, "sub": sub, "rate": [num, den],
                          "values": values}) + "\n")
    out.flush()
PY
python3 sink.py "$sink_port" sunk.jsonl & pids+=($!)
"$mograd" live --model model.h5 --listen "127.0.0.1:$relay_port" --forward "127.0.0.1:$sink_port" --record rec \
  --stop-after 60 > live.out 2> live.err & live_pid=$!; pids+=($live_pid)
for _ in $(seq 100); do
  grep -q "listening on" live.err 2>/dev/null && [ -e sunk.jsonl.ready ] && break
  sleep 0.1
done
grep -q "listening on 127.0.0.1:$relay_port" live.err || fail "mograd live did not start"

"$mograd" live --replay take.csv --to "127.0.0.1:$relay_port" --subject actor1 --device-id phone-1 --speed 2 > replay.out
grep -q "replay: 240 frames" replay.out || fail "replay: $(cat replay.out)"
for _ in $(seq 50); do [ "$(wc -l < sunk.jsonl)" -ge 240 ] && break; sleep 0.1; done
kill -TERM "$live_pid"
wait "$live_pid" || fail "mograd live exited with $? on SIGTERM"
grep -q "240 datagrams in, 240 frames out, 0 dropped" live.out || fail "summary: $(cat live.out)"
grep -q "latency receive to send: p50 [0-9]* us, p99 [0-9]* us" live.out || fail "no latency in the summary"
grep -q "SIGTERM: stopped, recordings flushed" live.err || fail "no stop message"

raw=$(ls rec/*_actor1_take1_raw.csv) && cleaned=$(ls rec/*_actor1_take1_clean.csv) || fail "recordings: $(ls rec)"
"$mograd" import --csv "$raw" --out raw.h5 > /dev/null 2> import.err || fail "mograd import cannot read $raw"
"$mograd" import --csv "$cleaned" --out cleaned.h5 > /dev/null 2>> import.err || fail "mograd import cannot read $cleaned"

python3 - take.csv clean.csv sunk.jsonl "$raw" "$cleaned" <<'PY'
import json, struct, sys
f32 = lambda text: struct.unpack("f", struct.pack("f", float(text)))[0]
def table(path):
    rows = [l.rstrip("\n").split(",") for l in open(path)]
    names = [n.lower() for n in rows[0]]
    return [(r[0], {names[i]: f32(r[i]) for i in range(2, len(r))}) for r in rows[1:]]
packet_names = """EyeBlinkLeft EyeLookDownLeft EyeLookInLeft EyeLookOutLeft EyeLookUpLeft EyeSquintLeft EyeWideLeft
EyeBlinkRight EyeLookDownRight EyeLookInRight EyeLookOutRight EyeLookUpRight EyeSquintRight EyeWideRight JawForward
JawLeft JawRight JawOpen MouthClose MouthFunnel MouthPucker MouthLeft MouthRight MouthSmileLeft MouthSmileRight
MouthFrownLeft MouthFrownRight MouthDimpleLeft MouthDimpleRight MouthStretchLeft MouthStretchRight MouthRollLower
MouthRollUpper MouthShrugLower MouthShrugUpper MouthPressLeft MouthPressRight MouthLowerDownLeft MouthLowerDownRight
MouthUpperUpLeft MouthUpperUpRight BrowDownLeft BrowDownRight BrowInnerUp BrowOuterUpLeft BrowOuterUpRight CheekPuff
CheekSquintLeft CheekSquintRight NoseSneerLeft NoseSneerRight TongueOut HeadYaw HeadPitch HeadRoll LeftEyeYaw
LeftEyePitch LeftEyeRoll RightEyeYaw RightEyePitch RightEyeRoll""".lower().split()
take, clean, raw_rec, clean_rec = table(sys.argv[1]), table(sys.argv[2]), table(sys.argv[4]), table(sys.argv[5])
sunk = [json.loads(l) for l in open(sys.argv[3])]
assert len(take) == len(clean) == len(sunk) == len(raw_rec) == len(clean_rec) == 240, \
    (len(take), len(clean), len(sunk), len(raw_rec), len(clean_rec))
changed = 0
for i, (s, (tc, want), (_, captured)) in enumerate(zip(sunk, clean, take)):
    assert s["subject"] == "actor1" and s["device"] == "phone-1" and s["rate"] == [60, 1], s
    hh, mm, ss, ff = tc.split(":")
    frame = ((int(hh) * 60 + int(mm)) * 60 + int(ss)) * 60 + int(float(ff))
    assert s["frame"] == frame and abs(s["sub"] - (float(ff) % 1)) < 1e-6, (i, s["frame"], s["sub"], tc)
    for name, v in zip(packet_names, s["values"]):
        assert struct.pack("f", v) == struct.pack("f", want[name]), (i, name, v, want[name])
        changed += v != captured[name]
    assert raw_rec[i][0] == tc and clean_rec[i][0] == tc, (raw_rec[i][0], tc)
    assert raw_rec[i][1] == captured and clean_rec[i][1] == want, i
assert changed > 240, "the cleaner changed almost nothing: is the model applied?"
assert any(s["values"][52] != 0 for s in sunk), "the head rotations should vary"
print(f"live e2e: 240 frames forwarded equal mograd clean bit for bit ({changed} values cleaned); recordings match")
PY

# kill -9 in the middle of a take: the recording holds whole rows, at most ~1 s behind.
mkdir rec9
"$mograd" live --listen "127.0.0.1:$relay_port" --record rec9 --status-every 0 > /dev/null 2> live9.err & live_pid=$!
pids+=($live_pid)
for _ in $(seq 100); do grep -q "listening on" live9.err 2>/dev/null && break; sleep 0.1; done
"$mograd" live --replay take.csv --to "127.0.0.1:$relay_port" > /dev/null & replay_pid=$!
sleep 2.5
kill -KILL "$live_pid"
wait "$replay_pid"
raw9=$(ls rec9/*_take_take1_raw.csv) || fail "no recording after kill -9: $(ls rec9)"
"$mograd" import --csv "$raw9" --out raw9.h5 > /dev/null 2>> import.err || fail "after kill -9, import cannot read $raw9"
python3 - "$raw9" <<'PY'
import sys
lines = open(sys.argv[1]).read().split("\n")
assert lines[-1] == "", "the file ends inside a row"
rows = len(lines) - 2
# 2.5 s of a 60 fps take were sent: 150 frames, of which at most the last second's are lost.
assert 60 <= rows <= 150, rows
print(f"live e2e: kill -9 after 2.5 s left {rows} whole rows")
PY
