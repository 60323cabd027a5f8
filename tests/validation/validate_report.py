"""Runs `shadediff diff` on a small scene and opens DIR/report.html in headless Chromium (Debian
package `chromium`): every <img> must have loaded (naturalWidth > 0). A copy of the report gets a
small inline script that writes the result into the DOM, which --dump-dom prints.
Usage: /usr/bin/python3 validate_report.py --shadediff EXE --workdir DIR [--chromium PATH]"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import common
from validate_metrics import SCENE

PROBE = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var bad = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); })
                .map(function (i) { return i.getAttribute('src'); });
  var p = document.createElement('pre');
  p.id = 'probe';
  p.textContent = 'PROBE images=' + imgs.length + ' broken=' + bad.length + ' [' + bad.join(',') + ']';
  document.body.appendChild(p);
});
</script>
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--shadediff', required=True)
    ap.add_argument('--workdir', required=True)
    ap.add_argument('--chromium', default=shutil.which('chromium') or '/usr/bin/chromium')
    args = ap.parse_args()
    wd = args.workdir
    shutil.rmtree(wd, ignore_errors=True)
    os.makedirs(wd)
    chk = common.Checker()
    scene = os.path.join(wd, 'scene.json')
    with open(scene, 'w') as f:
        f.write(SCENE)
    out = os.path.join(wd, 'diff')
    p = common.run([args.shadediff, 'diff', scene, '--out', out])
    chk.true('diff exits 0', p.returncode == 0, p.stderr.strip())
    chk.true('summary names the report', 'report.html' in p.stdout)
    report = os.path.join(out, 'report.html')
    with open(report) as f:
        html = f.read()
    srcs = re.findall(r'<img src="([^"]+)"', html)
    chk.true('report has images', len(srcs) >= 10, '(%d)' % len(srcs))
    chk.true('every image is a file beside the report',
             all(os.path.isfile(os.path.join(out, s)) and '/' not in s for s in srcs))
    with open(os.path.join(out, 'report.json')) as f:
        doc = json.load(f)
    chk.true('report.json lists the comparisons', len(doc['comparisons']) >= 3)

    if not os.path.exists(args.chromium):
        sys.exit('chromium not found (%s): install the Debian package chromium' % args.chromium)
    probe = os.path.join(out, 'report_probe.html')
    with open(probe, 'w') as f:
        f.write(html.replace('</body>', PROBE + '</body>'))
    profile = tempfile.mkdtemp(prefix='chromium-profile-')
    try:
        r = subprocess.run([args.chromium, '--headless', '--no-sandbox', '--disable-gpu',
                            '--disable-background-networking', '--disable-component-update', '--disable-sync',
                            '--no-first-run', '--user-data-dir=' + profile, '--virtual-time-budget=10000',
                            '--dump-dom', 'file://' + os.path.abspath(probe)],
                           capture_output=True, text=True, timeout=120)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    m = re.search(r'PROBE images=(\d+) broken=(\d+) \[([^\]]*)\]', r.stdout)
    chk.true('chromium ran the probe', m is not None, r.stderr[-500:] if m is None else '')
    if m:
        chk.true('chromium saw every image', int(m.group(1)) == len(srcs), '(%s of %d)' % (m.group(1), len(srcs)))
        chk.true('chromium loaded every image', m.group(2) == '0', 'broken: ' + m.group(3))
    chk.finish()


if __name__ == '__main__':
    main()
