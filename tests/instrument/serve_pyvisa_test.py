#!/usr/bin/python3
"""A real instrument client drives `vmst serve`: PyVISA (pyvisa-py) connects as a TCPIP
SOCKET resource, runs a compress-shear-scan session on the tiny preset, reads values and
errors, stops the server with SIGINT; `vmst run` of the replay protocol it wrote must give the
same session (sensor series and truth tables compared with h5diff) and the same metadata (the
objects and attributes of session.h5, the parameters, the expanded protocol), and its --json
summary must describe the session it wrote.

usage: serve_pyvisa_test.py VMST SOURCE_DIR   (exit 77: pyvisa missing, the test is skipped)
"""
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import json

try:
    import pyvisa
except ImportError:
    print("SKIP: python3-pyvisa and python3-pyvisa-py are not installed")
    sys.exit(77)

vmst, source = sys.argv[1], sys.argv[2]
work = tempfile.mkdtemp(prefix="vmst_serve_pyvisa_")
served, replayed = os.path.join(work, "served"), os.path.join(work, "replayed")
failures = []


def check(condition, what):
    print(("ok   " if condition else "FAIL ") + what)
    if not condition:
        failures.append(what)


server = subprocess.Popen([vmst, "serve", os.path.join(source, "tests/instrument/serve_tiny.yaml"),
                           "--preset", "tiny", "--port", "0", "--control-port", "0", "-o", served],
                          stdout=subprocess.PIPE, text=True)
port = control_port = None
for line in server.stdout:
    print("server: " + line.rstrip())
    m = re.search(r"listening on 127\.0\.0\.1:(\d+) \(control 127\.0\.0\.1:(\d+)\)", line)
    if m:
        port, control_port = int(m.group(1)), int(m.group(2))
        break
if port is None:
    print("FAIL the server did not start")
    sys.exit(1)

rm = pyvisa.ResourceManager("@py")
inst = rm.open_resource("TCPIP::127.0.0.1::%d::SOCKET" % port, read_termination="\n",
                        write_termination="\n", timeout=600000)
idn = inst.query("*IDN?")
check(idn.startswith("vmst,"), "*IDN? -> " + idn)
inst.write("*RST;*CLS")
check(inst.query("INST:STAT?") == "IDLE", "idle after *RST")

# A second client is refused while this one controls the instrument.
with socket.create_connection(("127.0.0.1", port)) as other:
    refusal = other.makefile().readline().strip()
check(refusal.startswith("-221,"), "second client refused: " + refusal)

# Errors: out of range, wrong state, unknown.
inst.write("LOAD:STR 45 kPa")
check(inst.query("SYST:ERR?").startswith("-222,"), "45 kPa is out of range (-222)")
inst.write("SHE:STEP 1 deg")
check(inst.query("SYST:ERR?").startswith("-221,"), "shear before a load is a settings conflict (-221)")
inst.write("LOAD:FROB 1")
check(inst.query("SYST:ERR?").startswith("-113,"), "unknown header (-113)")
check(inst.query("SYST:ERR?") == '0,"No error"', "queue empty")

# The session: the template's load, a 1 deg shear, a scan.
inst.write("LOAD:RATE 0.5 kPa/s;TOL 0.05 kPa;SETT 4 s")
inst.write("LOAD:STR 0.5 kPa")
check(inst.query("*OPC?") == "1", "loaded")
check(inst.query("INST:STAT?") == "HOLDING", "holding")
# The servo holds the load cell's noise-free force within the tolerance; a reading adds the
# cell's noise (2 uN sd, 51 Pa on the tiny cell's face: one reading misses 50 Pa one time in
# three) and its 1 uN resolution. So the true force (control channel) is held to the tolerance,
# the reading to the true force within five sd.
force, stress = float(inst.query("MEAS:FORC?")), float(inst.query("MEAS:STR?"))
with socket.create_connection(("127.0.0.1", control_port)) as control:
    control.sendall(b"TRUT:FORC?\n")
    true_force = float(control.makefile().readline())
true_stress = true_force * stress / force
check(abs(true_stress - 500) < 50, "normal stress %.1f Pa (true) within the tolerance of 500 Pa" % true_stress)
check(abs(force - true_force) < 5 * 2e-6 + 1e-6,
      "load cell reads %.3g N (%.1f Pa), true %.3g N" % (force, stress, true_force))
inst.write("SHE:VEL 0.5;STEP 1")
check(inst.query("*OPC?") == "1", "sheared")
angle = float(inst.query("MEAS:ANGL?"))
# The encoder's latest sample (10 Hz): up to 0.1 s x 0.5 deg/s before the end of the move.
check(0.95 - 0.002 <= angle <= 1 + 0.002, "upper piston at %.4f deg" % angle)
torque = float(inst.query("MEAS:TORQ?"))
check(torque == torque, "torque %.3g N m" % torque)
inst.write("SCAN:STAR")
check(inst.query("*OPC?") == "1", "scanned")
result = inst.query("SCAN:RES?").strip('"')
check(result.endswith("steps/step_0002.h5") and os.path.exists(result), "tomogram at " + result)
check(inst.query("SESS:STEP?") == "3", "three steps recorded")
check(inst.query("SYST:ERR?") == '0,"No error"', "no error in the session")

with socket.create_connection(("127.0.0.1", control_port)) as control:
    control.sendall(b"TRUT:PART?\n")
    particles = int(control.makefile().readline())
check(particles > 100, "%d particles (control channel)" % particles)

inst.close()
server.send_signal(signal.SIGINT)
rest = server.communicate(timeout=120)[0]
print("server: " + rest.strip())
check(server.returncode == 0, "server exit status 0 after SIGINT")
replay = os.path.join(served, "replay.yaml")
check(os.path.exists(replay), "replay protocol written")

run = subprocess.run([vmst, "run", replay, "--preset", "tiny", "-o", replayed, "--json"], capture_output=True,
                     text=True)
print(run.stdout)
check(run.returncode == 0, "vmst run of the replay protocol: " + run.stderr.strip()[-200:])


def h5_objects(path):
    """The objects and attributes of an HDF5 file (external links followed) as paths, from h5dump -H."""
    paths, stack = [], []
    for line in subprocess.run(["h5dump", "-H", path], capture_output=True, text=True).stdout.splitlines()[1:]:
        m = re.match(r'^( *)(GROUP|DATASET|ATTRIBUTE|EXTERNAL_LINK) "([^"]*)"', line)
        if not m:
            continue
        depth = len(m.group(1)) // 3
        del stack[depth:]
        stack.append(m.group(3))
        paths.append(m.group(2) + " " + "/".join(stack))
    return paths


def h5_value(path, dataset):
    out = subprocess.run(["h5dump", "-y", "-w", "0", "-d", dataset, path], capture_output=True, text=True).stdout
    return out[out.find("DATA {"):] if "DATA {" in out else None


# Metadata parity: a served session records what `vmst run` of its replay records. The protocol
# as given differs (the served template, the replay file); everything else is the same.
sa, sb = os.path.join(served, "session.h5"), os.path.join(replayed, "session.h5")
objects_a, objects_b = h5_objects(sa), h5_objects(sb)
check(len(objects_a) > 30 and objects_a == objects_b,
      "session.h5: the same %d objects and attributes (%s)" % (len(objects_a),
                                                               sorted(set(objects_a) ^ set(objects_b))[:6]))
for name in ["parameters", "protocol_expanded", "preset", "seed", "time_compression", "vmst_version", "name",
             "format", "completed_steps"]:
    va, vb = h5_value(sa, "/entry/vmst/" + name), h5_value(sb, "/entry/vmst/" + name)
    check(va is not None and va == vb, "metadata %s identical" % name)
expanded = h5_value(sa, "/entry/vmst/protocol_expanded") or ""
check(len(re.findall(r"\d+ (set_load|shear|scan) line=", expanded)) == 3, "three actions expanded: " + expanded[:300])

# The --json summary of the replayed run against the session it wrote.
try:
    summary = json.loads(run.stdout)
except ValueError as error:
    summary = {}
    check(False, "--json output parses: %s" % error)
for key in ["session", "preset", "particles", "e_el_Pa", "stiffness_ratio", "time_step_s", "time_compression",
            "inertial_number", "wall_time_s", "steps", "tomograms", "failure"]:
    check(key in summary, "--json has %s" % key)
parameters = h5_value(sb, "/entry/vmst/parameters") or ""


def parameter(key):
    m = re.search(r"\b" + re.escape(key) + r" = ([-+0-9.eE]+)", parameters)
    return float(m.group(1)) if m else None


check(summary.get("session") == replayed and summary.get("preset") == "tiny", "--json names the session and preset")
check(summary.get("steps") == 3 and summary.get("tomograms") == 1, "--json: 3 steps, 1 tomogram")
check(summary.get("particles") == parameter("dem.particles"), "--json particles = the session's dem.particles")
# The session prints 9 significant digits, the JSON 10: equal to 5e-9 relative.
check(summary.get("time_step_s") is not None and abs(summary["time_step_s"] - parameter("dem.time_step")) <=
      1e-8 * parameter("dem.time_step"), "--json time step = the session's dem.time_step")
check(summary.get("time_compression") is not None and abs(summary["time_compression"] -
      parameter("clock.time_compression")) <= 1e-8 * parameter("clock.time_compression"),
      "--json time compression = the session's")
check(summary.get("failure") == "" and summary.get("wall_time_s", 0) > 0, "--json: no failure, a wall time")
actions = [s.get("action") for s in summary.get("step_list", [])]
check(actions == ["set_load", "shear", "scan"], "--json step list: %s" % actions)


def h5diff(a, b, objects):
    for obj in objects:
        d = subprocess.run(["h5diff", a, b, obj], capture_output=True, text=True)
        if d.returncode != 0:
            return "%s: %s" % (obj, (d.stdout + d.stderr).strip()[:300])
    return ""


for step in range(3):
    name = "step_%04d.h5" % step
    a, b = os.path.join(served, "steps", name), os.path.join(replayed, "steps", name)
    listing = subprocess.run(["h5ls", "-r", a], capture_output=True, text=True).stdout
    logs = [line.split()[0] for line in listing.splitlines()
            if line.split()[0].endswith("/time") or line.split()[0].endswith("/value")]
    check(len(logs) >= 10, "step %d: %d sensor datasets" % (step, len(logs)))
    why = h5diff(a, b, logs)
    check(why == "", "step %d: sensor series identical %s" % (step, why))
    ta, tb = os.path.join(served, "truth", name), os.path.join(replayed, "truth", name)
    if os.path.exists(ta) or os.path.exists(tb):
        listing = subprocess.run(["h5ls", "-r", ta], capture_output=True, text=True).stdout
        tables = [line.split()[0] for line in listing.splitlines() if "Dataset" in line]
        why = h5diff(ta, tb, tables)
        check(why == "", "step %d: truth tables identical (%d datasets) %s" % (step, len(tables), why))

print("%d failure(s); files in %s" % (len(failures), work))
if not failures:
    subprocess.run(["rm", "-rf", work])
sys.exit(1 if failures else 0)
