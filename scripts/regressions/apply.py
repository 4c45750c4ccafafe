#!/usr/bin/env python3
# Applies one regression of issue 48 item 9 (lower, rotated, friction, noise, iou, lift) to the
# checkout in the current folder; scripts/regressions/run drives it, docs/results.md records what
# each one's gates caught. An edit that no longer finds its code stops with the file and the text.
import re, sys, subprocess, glob
m = sys.argv[1]
def edit(path, old, new, count=1):
    s = open(path).read()
    assert s.count(old) >= 1, (path, old)
    s = s.replace(old, new, count)
    open(path, 'w').write(s)
if m == 'lower':
    edit('src/grasp/project.rs', 'pose: tool_pose(&plane, view.approach, gripper, fingertip_m, open_m),',
         'pose: tool_pose(&plane, view.approach, gripper, fingertip_m - 0.01, open_m),')
elif m == 'rotated':
    p = 'src/predict/analytic/mod.rs'
    turn = '.into_iter().map(|g: Grasp5| Grasp5 { angle_rad: crate::grasp::wrap_half_turn(g.angle_rad + std::f64::consts::FRAC_PI_2), ..g }).collect::<Vec<_>>()'
    # predict_for (the closed loop: batch, bench, trial) and predict (cornell-eval), both turned.
    edit(p, 'self.predict_for_gripper(rgbd, camera.intrinsics.fx, limits)\n',
         'Ok(self.predict_for_gripper(rgbd, camera.intrinsics.fx, limits)?' + turn + ')\n')
    edit(p, """            .filter(Grasp5::is_valid)
            .collect())
    }

    fn predict_for(""", """            .filter(Grasp5::is_valid)
            .collect::<Vec<_>>()""" + turn + """)
    }

    fn predict_for(""")
elif m == 'friction':
    for p in glob.glob('scenes/*.ron'):
        s = open(p).read()
        s = re.sub(r'friction: ([0-9.]+)', lambda mm: 'friction: %r' % (float(mm.group(1)) / 2), s)
        open(p, 'w').write(s)
elif m == 'noise':
    subprocess.check_call(['python3', 'scripts/regressions/noise.py', 'models/ggcnn-rgbd-synth/checkpoint.safetensors'])
elif m == 'iou':
    edit('src/grasp/metric.rs', 'pub const JACCARD_THRESHOLD: f64 = 0.25;', 'pub const JACCARD_THRESHOLD: f64 = 0.2;')
elif m == 'lift':
    edit('src/sim/trial/phases.rs', '(1.5 * config.lift_height_m / (config.lift_speed_m_s * config.dt_s)).ceil() as usize;',
         '(1.5 * config.lift_height_m / (config.lift_speed_m_s * config.dt_s)).ceil() as usize / 2;')
else:
    raise SystemExit('unknown ' + m)
