#!/usr/bin/python3
"""A real instrument client drives `vmst serve`: PyVISA (pyvisa-py) connects as a TCPIP
SOCKET resource, runs a compress-shear-scan session on the tiny preset, reads values and
errors, stops the server with SIGINT; `vmst run` of the replay protocol it wrote must give the
same session (sensor series and truth tables compared with h5diff).

usage: serve_pyvisa_test.py VMST SOURCE_DIR   (exit 77: pyvisa missing, the test is skipped)
"""
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile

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
stress = float(inst.query("MEAS:STR?"))
check(abs(stress - 500) < 50, "normal stress %.1f Pa within the tolerance of 500 Pa" % stress)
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

run = subprocess.run([vmst, "run", replay, "--preset", "tiny", "-o", replayed], capture_output=True, text=True)
print(run.stdout)
check(run.returncode == 0, "vmst run of the replay protocol: " + run.stderr.strip()[-200:])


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
