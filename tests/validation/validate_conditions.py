"""The numbers `compare` conditions read, checked against independent sources: p99, p999 and over(T)
against numpy on generated pairs, and hdr_flip against the known answers of NVIDIA's FLIP tool
(tests/data/hdr-flip/answers.json) for every tone mapper; and --junit output parsed and held to
the JUnit XML schema's required structure.
Usage: /usr/bin/python3 validate_conditions.py --shadediff EXE --data DIR --workdir DIR"""
import json
import os
import xml.etree.ElementTree as ET

import numpy as np

import common


def main():
    a = common.required_options('shadediff', 'data', 'workdir')
    os.makedirs(a.workdir, exist_ok=True)
    chk = common.Checker()

    # Generated pairs: random errors of different spreads and a sparse set of large outliers.
    rng = np.random.default_rng(13)
    for name, scale, outliers in (('uniform', 0.05, 0), ('outliers', 0.002, 40), ('hdr', 2.0, 10)):
        ref = rng.uniform(0, 1 if name != 'hdr' else 4, (37, 53, 3)).astype(np.float32)
        test = (ref + rng.normal(0, scale, ref.shape)).astype(np.float32)
        flat = test.reshape(-1, 3)
        for i in rng.choice(flat.shape[0], outliers, replace=False):
            flat[i, rng.integers(3)] += 0.5
        rp, tp = os.path.join(a.workdir, name + '_ref.tif'), os.path.join(a.workdir, name + '_test.tif')
        common.write_float_tiff(rp, ref)
        common.write_float_tiff(tp, test)
        err = np.abs(test.astype(np.float32) - ref.astype(np.float32)).max(axis=2).ravel()
        ts = (0.001, 0.01, 0.1, float(np.median(err)))
        conds = []
        for t in ts:
            conds += ['--warn-on', 'over(%.17g) > 2' % t]
        j, _ = common.compare_json(a.shadediff, rp, tp, a.workdir, conds)
        m = j['metrics']
        chk.close(name + ' p99 vs numpy.percentile', m['p99'], float(np.percentile(err.astype(np.float64), 99)), 1e-7)
        chk.close(name + ' p999 vs numpy.percentile', m['p999'], float(np.percentile(err.astype(np.float64), 99.9)), 1e-7)
        for t, c in zip(ts, j['conditions']):
            chk.close(name + ' over(%.4g) vs numpy' % t, c['value'], float(np.mean(err > t)), 1e-12)
        iy, ix = divmod(int(np.argmax(err)), ref.shape[1])
        chk.true(name + ' largest error pixel', (j['largest_error']['x'], j['largest_error']['y']) == (ix, iy),
                 '(%s, %s) vs numpy (%d, %d)' % (j['largest_error']['x'], j['largest_error']['y'], ix, iy))

    # HDR-FLIP known answers: the mean within 1e-4, the exposure range as the tool prints it.
    with open(os.path.join(a.data, 'answers.json')) as f:
        answers = json.load(f)
    ref = os.path.join(a.data, 'reference.exr')
    for case in ('gloss', 'shift'):
        for tm, want in answers[case].items():
            j, _ = common.compare_json(a.shadediff, ref, os.path.join(a.data, case + '.exr'), a.workdir,
                                       ['--tonemapper', tm])
            chk.close('hdr_flip %s %s mean' % (case, tm), j['metrics']['hdr_flip'], want['mean'], 1e-4)
            chk.close('hdr_flip %s %s start exposure' % (case, tm), j['hdr_flip']['start_exposure'],
                      want['start_exposure'], 5.1e-5)
            chk.close('hdr_flip %s %s stop exposure' % (case, tm), j['hdr_flip']['stop_exposure'],
                      want['stop_exposure'], 5.1e-5)
            chk.true('hdr_flip %s %s exposures' % (case, tm), j['hdr_flip']['exposures'] == want['num_exposures'])
    # JUnit: testsuites > testsuite (name, tests, failures, errors; properties before testcases) >
    # testcase (name, classname) with failure (message) or skipped; counts agree with the elements.
    for label, conds, want in (('fail', ['--fail-on', 'mae > 0'], 'failure'), ('pass', ['--fail-on', 'mae > 100'], None),
                               ('none', [], 'skipped')):
        xml = os.path.join(a.workdir, label + '.xml')
        common.run([a.shadediff, 'compare', rp, tp, '--quiet', '--junit', xml, *conds])
        root = ET.parse(xml).getroot()
        ok = root.tag == 'testsuites'
        cases = failures = skipped = 0
        for suite in root:
            ok &= suite.tag == 'testsuite' and all(k in suite.attrib for k in ('name', 'tests', 'failures', 'errors'))
            tags = [c.tag for c in suite]
            ok &= 'testcase' in tags and set(tags) <= {'properties', 'testcase', 'system-out', 'system-err'}
            ok &= 'properties' not in tags or tags.index('properties') < tags.index('testcase')
            for prop in suite.iter('property'):
                ok &= 'name' in prop.attrib and 'value' in prop.attrib
            n_case = n_fail = n_skip = 0
            for case in suite.findall('testcase'):
                n_case += 1
                ok &= 'name' in case.attrib and 'classname' in case.attrib
                for child in case:
                    ok &= child.tag in ('failure', 'error', 'skipped', 'system-out', 'system-err')
                    if child.tag == 'failure':
                        n_fail += 1
                        ok &= 'message' in child.attrib
                    n_skip += child.tag == 'skipped'
            ok &= int(suite.get('tests')) == n_case and int(suite.get('failures')) == n_fail
            ok &= int(suite.get('skipped', '0')) == n_skip and int(suite.get('errors')) == 0
            cases += n_case
            failures += n_fail
            skipped += n_skip
        ok &= int(root.get('tests')) == cases == 1 and int(root.get('failures')) == failures
        ok &= (want == 'failure') == (failures == 1) and (want == 'skipped') == (skipped == 1)
        mae = [p.get('value') for p in root.iter('property') if p.get('name') == 'mae']
        ok &= len(mae) == 1 and float(mae[0]) > 0
        chk.true('junit %s: schema structure, counts, verdict' % label, ok)
    chk.finish()


if __name__ == '__main__':
    main()
