#!/usr/bin/env bash
# CLI behaviour of `poise fit --clip` and `poise eval`:
# - fit a real clip (Bandai walk, CMU 3dsMax 131_01, each trimmed to 120 frames to keep
#   the test fast) to the canonical
#   body: the output has the source's frame count and frame time, the report
#   carries the documented keys and a median joint error <= 20 mm;
# - canonical -> canonical refit: fitting our own output again and comparing with
#   poise eval gives MPJPE <= 1 mm; eval --json has mpjpe_mm, angle_rms_deg,
#   per_joint_mm (object by joint name);
# - bad input gives one line "poise: error: ..." and no output file: a clip with
#   nothing mappable, an unknown preset, missing -o, eval of clips with different
#   frame counts, eval of a non-canonical clip, both --clip and --tracks;
# - tracks: synth studio4 (24 frames of its range of motion) -> poise track ->
#   poise fit --tracks with only what a user has (videos, rig, nominal layout):
#   report keys, frame count, the frame time taken from the track file's fps,
#   a loose MPJPE bound (the accuracy checks on the whole capture are
#   cli.fit_studio4's), eval's per_frame_mm (one per frame, averaging to the
#   MPJPE), fits with --threads 1 and --threads 2 byte-identical; --save-subject
#   then --subject (no calibration) lands within 2 mm of the calibrated fit, the
#   subject as --layout is the start (held: the --subject fit byte for byte;
#   calibrated again on its take: lengths move under 1 %), progress on a
#   terminal names every stage in order (none when stderr is a file), and
#   a plain layout as --subject, --subject with --neutral or with --layout, and
#   --save-subject with --clip fail clearly, and an unwritable --save-subject
#   or --report fails before the fit with no clip written; bad tracks (unknown tag,
#   unknown camera, no detection, an inconsistent rig, a bad '# fps:'), bad
#   --neutral ranges, a negative --smoothness and --calibration-frames 1 fail
#   clearly.
source "$(dirname "${BASH_SOURCE[0]}")/lib.bash" fit_cli

frames_of() { awk -F: '/^Frames/ {gsub(/[ \t\r]/, "", $2); print $2; exit}' "$1"; }
frame_time_of() { awk -F: '/^Frame Time/ {gsub(/[ \t\r]/, "", $2); print $2; exit}' "$1"; }

# 1. Real clips.
WALK_FULL="$DATA/bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/dataset-1_walk_normal_001.bvh"
WALK="$T/dataset-1_walk_normal_001.bvh"
"$POISE" convert "$WALK_FULL" --frames 0:119 -o "$WALK" 2>"$T/conv.err" ||
    fail "convert for the Bandai clip: $(cat "$T/conv.err")"
"$POISE" convert "$DATA/cmu-bvh11/resources/131_01.bvh" --frames 0:119 -o "$T/cmu.bvh" 2>"$T/conv.err" ||
    fail "convert for the CMU clip: $(cat "$T/conv.err")"
for src in "$WALK" "$T/cmu.bvh"; do
    name=$(basename "$src" .bvh)
    if ! "$POISE" fit --clip "$src" -o "$T/$name.fit.bvh" --report "$T/$name.json" 2>"$T/fit.err"; then
        fail "fit $name: $(cat "$T/fit.err")"
        continue
    fi
    [ -s "$T/fit.err" ] && fail "fit $name printed on stderr: $(cat "$T/fit.err")" || ok
    [ "$(frames_of "$src")" = "$(frames_of "$T/$name.fit.bvh")" ] && ok ||
        fail "$name: $(frames_of "$T/$name.fit.bvh") frames written for $(frames_of "$src")"
    $PY - "$T/$name.json" "$(frame_time_of "$src")" "$(frame_time_of "$T/$name.fit.bvh")" <<'EOF' && ok || fail "$name report"
import json, sys
r = json.load(open(sys.argv[1]))
for k in ("frames", "joint_error_median_mm", "joint_error_max_mm", "time_s", "per_joint_mm"):
    assert k in r, k
assert abs(float(sys.argv[2]) - float(sys.argv[3])) < 1e-9, (sys.argv[2], sys.argv[3])
assert isinstance(r["per_joint_mm"], dict) and "knee_l" in r["per_joint_mm"]
assert r["joint_error_median_mm"] <= 20.0, r["joint_error_median_mm"]
print("%s: median %.2f mm, max %.1f mm, %.0f frames/s" % (sys.argv[1], r["joint_error_median_mm"],
      r["joint_error_max_mm"], r["frames"] / r["time_s"]))
EOF
done

# 2. Canonical -> canonical refit, measured by poise eval.
A="$T/dataset-1_walk_normal_001.fit.bvh"
if "$POISE" fit --clip "$A" -o "$T/refit.bvh" 2>"$T/refit.err"; then
    ok
    if "$POISE" eval "$A" "$T/refit.bvh" --json >"$T/eval.json" 2>"$T/eval.err"; then
        $PY - "$T/eval.json" <<'EOF' && ok || fail "eval of the canonical refit"
import json, sys
r = json.load(open(sys.argv[1]))
for k in ("mpjpe_mm", "angle_rms_deg", "segment_dir_rms_deg", "per_joint_mm", "root_pos_mm"):
    assert k in r, k
assert isinstance(r["per_joint_mm"], dict) and "wrist_r" in r["per_joint_mm"]
print("canonical refit: MPJPE %.4f mm, angle RMS %.3f deg" % (r["mpjpe_mm"], r["angle_rms_deg"]))
assert r["mpjpe_mm"] <= 1.0, r["mpjpe_mm"]
EOF
    else
        fail "eval: $(cat "$T/eval.err")"
    fi
    "$POISE" eval "$A" "$A" >"$T/eval.txt" 2>&1 && grep -q "MPJPE *0.000 mm" "$T/eval.txt" && ok ||
        fail "eval of a clip with itself: $(cat "$T/eval.txt")"
else
    fail "refit: $(cat "$T/refit.err")"
fi

# 3. Bad input: one error line, exit non-zero, no output.
expect_error() { # description, expected text, command...
    local what=$1 text=$2
    shift 2
    rm -f "$T/bad.bvh"
    if "$@" >"$T/bad.out" 2>"$T/bad.err"; then
        fail "$what: exit 0"
        return
    fi
    if [ "$(wc -l <"$T/bad.err")" -ne 1 ] || ! grep -q "^poise: error: " "$T/bad.err"; then
        fail "$what: stderr is not one error line: $(cat "$T/bad.err")"
        return
    fi
    grep -qi -- "$text" "$T/bad.err" || { fail "$what: message lacks '$text': $(cat "$T/bad.err")"; return; }
    [ -e "$T/bad.bvh" ] && { fail "$what: output written"; return; }
    echo "$what -> $(cat "$T/bad.err")"
    ok
}
cat >"$T/nothing.bvh" <<'EOF'
HIERARCHY
ROOT box
{
	OFFSET 0 0 0
	CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
	JOINT lid
	{
		OFFSET 0 10 0
		CHANNELS 3 Zrotation Xrotation Yrotation
		End Site
		{
			OFFSET 0 5 0
		}
	}
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 90 0 0 0 0 0 0 0
0 90 0 0 0 0 10 0 0
EOF
expect_error "nothing mappable" "nothing to fit" "$POISE" fit --clip "$T/nothing.bvh" -o "$T/bad.bvh"
expect_error "unknown preset" "preset\|map" "$POISE" fit --clip "$WALK" --map no-such-preset -o "$T/bad.bvh"
expect_error "missing -o" "-o" "$POISE" fit --clip "$WALK"
expect_error "neutral with --clip" "neutral" "$POISE" fit --clip "$WALK" --neutral 0:2 -o "$T/bad.bvh"
expect_error "clip and tracks" "either" "$POISE" fit --clip "$WALK" --tracks x.csv -o "$T/bad.bvh"
expect_error "missing source" "no-such.bvh" "$POISE" fit --clip "$T/no-such.bvh" -o "$T/bad.bvh"
"$POISE" convert "$A" --frames 0:9 -o "$T/short.bvh" 2>/dev/null
expect_error "eval frame mismatch" "frames" "$POISE" eval "$A" "$T/short.bvh"
expect_error "eval of a non-canonical clip" "canonical" "$POISE" eval "$WALK_FULL" "$A"
expect_error "eval with one clip" "TEST.bvh" "$POISE" eval "$A"

# 4. Tracks: synth -> track -> fit.
S="$T/studio4"
if "$POISE" synth "$POISE_SOURCE_DIR/data-synthetic/scenes/studio4.json" -o "$S" --frames 24 \
    --no-calibration 2>"$T/synth.err" &&
    "$POISE" track --rig "$S/rig.json" "$S/cam0.avi" "$S/cam1.avi" "$S/cam2.avi" "$S/cam3.avi" \
        --decimate 1 -o "$S/tracks.csv" 2>"$T/track.err"; then
    if "$POISE" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" --layout "$S/layout.json" \
        -o "$S/fit.bvh" --report "$S/fit.json" --save-subject "$S/subject.json" 2>"$T/fitt.err"; then
        ok
        "$POISE" eval "$S/truth.bvh" "$S/fit.bvh" --json >"$S/eval.json" 2>"$T/evalt.err" || fail "eval tracks fit"
        $PY - "$S/fit.json" "$S/eval.json" <<'EOF' && ok || fail "tracks fit report / accuracy"
import json, sys
r, e = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
for k in ("frames", "reprojection_rms_px", "flagged_frames", "time_s", "per_camera_rms_px",
          "per_tag_rms_px", "placements", "body"):
    assert k in r, k
assert r["frames"] == 24, r["frames"]
assert "bridged_joint_frames" in r
print("studio4 (24 frames of the range of motion): MPJPE %.1f mm, angle RMS %.2f deg (segment "
      "directions %.2f deg), reprojection RMS %.3f px, %d flagged, %.0f frames/s"
      % (e["mpjpe_mm"], e["angle_rms_deg"], e["segment_dir_rms_deg"], r["reprojection_rms_px"],
         len(r["flagged_frames"]), r["frames"] / r["time_s"]))
assert e["mpjpe_mm"] <= 30.0, e["mpjpe_mm"]
assert r["reprojection_rms_px"] < 2.0, r["reprojection_rms_px"]
assert len(e["per_frame_mm"]) == 24 and abs(sum(e["per_frame_mm"]) / 24 - e["mpjpe_mm"]) < 1e-6
EOF
        [ "$(frame_time_of "$S/fit.bvh")" = "$(frame_time_of "$S/truth.bvh")" ] && ok ||
            fail "frame time $(frame_time_of "$S/fit.bvh") is not the videos' $(frame_time_of "$S/truth.bvh")"
    else
        fail "fit --tracks: $(cat "$T/fitt.err")"
    fi
    # The saved subject: tracking with it, no calibration, lands where the
    # calibrated fit did (the same subject, one tracking pass fewer).
    if "$POISE" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" --subject "$S/subject.json" \
        -o "$S/fit_subject.bvh" --report "$S/fit_subject.json" 2>"$T/fits.err"; then
        "$POISE" eval "$S/truth.bvh" "$S/fit_subject.bvh" --json >"$S/eval_subject.json" &&
            "$POISE" eval "$S/fit.bvh" "$S/fit_subject.bvh" --json >"$S/eval_same.json" &&
            $PY - "$S" <<'EOF' && ok || fail "fit --subject"
import json, sys
d = sys.argv[1]
sub, cal = json.load(open(d + "/eval_subject.json")), json.load(open(d + "/eval.json"))
same, r = json.load(open(d + "/eval_same.json")), json.load(open(d + "/fit_subject.json"))
s = json.load(open(d + "/subject.json"))
assert len(s["tags"]) == 26 and len(s["body"]["bones_m"]) == 21, s.keys()
print("--subject: MPJPE %.2f mm (calibrated fit %.2f mm), %.2f mm from the calibrated fit, "
      "calibration %.2f s" % (sub["mpjpe_mm"], cal["mpjpe_mm"], same["mpjpe_mm"],
                               r["calibration_time_s"]))
assert r["calibration_time_s"] == 0
assert same["mpjpe_mm"] <= 2.0, same["mpjpe_mm"]
assert sub["mpjpe_mm"] <= cal["mpjpe_mm"] + 1.0, (sub["mpjpe_mm"], cal["mpjpe_mm"])
EOF
    else
        fail "fit --subject: $(cat "$T/fits.err")"
    fi
    # Progress on a terminal (script(1) gives the fit one): every stage in
    # order, then the end; none when stderr is a file (the fits above).
    if command -v script >/dev/null; then
        script -qec "'$POISE' fit --tracks '$S/tracks.csv' --rig '$S/rig.json' --layout \
            '$S/layout.json' -o '$T/progress.bvh'" /dev/null >"$T/progress.txt" 2>&1
        got=$(tr '\r' '\n' <"$T/progress.txt" | sed -n 's/^fit: \([a-z]*\), stage \([0-9]*\) of \([0-9]*\).*/\1 \2\/\3/p' | tr '\n' ' ')
        want="tracking 1/6 calibrating 2/6 tracking 3/6 calibrating 4/6 tracking 5/6 smoothing 6/6 "
        if [ "$got" = "$want" ] && grep -q "fit: done in" "$T/progress.txt" && [ ! -s "$T/fitt.err" ]; then
            echo "progress on a terminal: $got"
            ok
        else
            fail "progress on a terminal: '$got' (want '$want'), stderr to a file: $(wc -c <"$T/fitt.err") bytes"
        fi
    fi
    # A subject as --layout: its body is the start, not the default one. Held
    # (--no-placements --no-proportions) it is the --subject fit byte for byte;
    # calibrated from it, the same take's lengths move under 1 %.
    if "$POISE" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" --layout "$S/subject.json" \
        --no-placements --no-proportions -o "$S/fit_held.bvh" 2>"$T/fith.err" &&
        "$POISE" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" --layout "$S/subject.json" \
            -o "$S/fit_again.bvh" --report "$S/fit_again.json" 2>"$T/fita.err"; then
        cmp -s "$S/fit_held.bvh" "$S/fit_subject.bvh" && ok ||
            fail "a held subject as --layout differs from --subject"
        $PY - "$S" <<'EOF' && ok || fail "calibration from a subject as --layout"
import json, sys
d = sys.argv[1]
s, r = json.load(open(d + "/subject.json")), json.load(open(d + "/fit_again.json"))
moved = {b: 100 * (r["body"]["bones_m"][b] / s["body"]["bones_m"][b] - 1) for b in s["body"]["bones_m"]}
worst = max(moved, key=lambda b: abs(moved[b]))
print("a subject as --layout, calibrated again on its own take: bones moved at most %+.2f %% (%s)"
      % (moved[worst], worst))
assert abs(moved[worst]) < 1.0, (worst, moved[worst])
EOF
    else
        fail "a subject as --layout: $(cat "$T/fith.err" "$T/fita.err" 2>/dev/null)"
    fi
    expect_error "a layout as --subject" "body" "$POISE" fit --tracks "$S/tracks.csv" \
        --rig "$S/rig.json" --subject "$S/layout.json" -o "$T/bad.bvh"
    expect_error "--subject with --neutral" "calibrated already" "$POISE" fit --tracks \
        "$S/tracks.csv" --rig "$S/rig.json" --subject "$S/subject.json" --neutral 0:1 -o "$T/bad.bvh"
    expect_error "--subject and --layout" "either" "$POISE" fit --tracks "$S/tracks.csv" \
        --rig "$S/rig.json" --layout "$S/layout.json" --subject "$S/subject.json" -o "$T/bad.bvh"
    expect_error "--save-subject with --clip" "save-subject" "$POISE" fit --clip "$WALK" \
        --save-subject "$T/s.json" -o "$T/bad.bvh"
    # An output that cannot be written fails before the fit, with nothing
    # written (until fit9 the clip was written and --save-subject failed after).
    expect_error "unwritable --save-subject" "no-such-dir/s.json" "$POISE" fit --tracks \
        "$S/tracks.csv" --rig "$S/rig.json" --layout "$S/layout.json" -o "$T/bad.bvh" \
        --save-subject "$T/no-such-dir/s.json"
    expect_error "unwritable --report" "no-such-dir/r.json" "$POISE" fit --clip "$WALK" \
        -o "$T/bad.bvh" --report "$T/no-such-dir/r.json"
    expect_error "-o a directory" "is a directory" "$POISE" fit --clip "$WALK" -o "$T"
    # Bad tracks.
    head -n 20 "$S/tracks.csv" | sed -E '$ s/^([0-9]+),([0-9]+),[0-9]+,/\1,\2,999,/' >"$T/badtag.csv"
    expect_error "unknown tag" "999" "$POISE" fit --tracks "$T/badtag.csv" --rig "$S/rig.json" \
        --layout "$S/layout.json" -o "$T/bad.bvh"
    head -n 20 "$S/tracks.csv" | sed -E '$ s/^([0-9]+),[0-9]+,/\1,7,/' >"$T/badcam.csv"
    expect_error "unknown camera" "camera" "$POISE" fit --tracks "$T/badcam.csv" --rig "$S/rig.json" \
        --layout "$S/layout.json" -o "$T/bad.bvh"
    expect_error "neutral stance past the end" "neutral" "$POISE" fit --tracks "$S/tracks.csv" \
        --rig "$S/rig.json" --layout "$S/layout.json" --neutral 500:510 -o "$T/bad.bvh"
    expect_error "neutral range backwards" "neutral" "$POISE" fit --tracks "$S/tracks.csv" \
        --rig "$S/rig.json" --layout "$S/layout.json" --neutral 3:1 -o "$T/bad.bvh"
    expect_error "neutral with --no-placements" "neutral" "$POISE" fit --tracks "$S/tracks.csv" \
        --rig "$S/rig.json" --layout "$S/layout.json" --neutral 0:1 --no-placements -o "$T/bad.bvh"
    expect_error "negative smoothness" "smoothness" "$POISE" fit --tracks "$S/tracks.csv" \
        --rig "$S/rig.json" --layout "$S/layout.json" --smoothness -1 -o "$T/bad.bvh"
    expect_error "one calibration frame" "calibration-frames" "$POISE" fit --tracks \
        "$S/tracks.csv" --rig "$S/rig.json" --layout "$S/layout.json" --calibration-frames 1 \
        -o "$T/bad.bvh"
    # The same result for any --threads, bit for bit (the help's promise).
    for i in 1 2; do
        "$POISE" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" --layout "$S/layout.json" \
            --threads $i -o "$T/rep$i.bvh" 2>>"$T/rep.err" || fail "fit --threads $i: $(cat "$T/rep.err")"
    done
    cmp -s "$T/rep1.bvh" "$T/rep2.bvh" && ok || fail "fits with --threads 1 and 2 differ"
    sed 's/^# frames: .*/&\n# fps: 0/' "$S/tracks.csv" >"$T/badfps.csv"
    expect_error "tracks with '# fps: 0'" "fps" "$POISE" fit --tracks "$T/badfps.csv" \
        --rig "$S/rig.json" --layout "$S/layout.json" -o "$T/bad.bvh"
    grep -E '^(#|frame)' "$S/tracks.csv" >"$T/empty.csv"
    expect_error "empty tracks" "no detection" "$POISE" fit --tracks "$T/empty.csv" --rig "$S/rig.json" \
        --layout "$S/layout.json" -o "$T/bad.bvh"
    $PY - "$S/rig.json" "$T/badrig.json" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
r["cameras"][0]["R"] = [1, 0, 0, 0, 2, 0, 0, 0, 1]
json.dump(r, open(sys.argv[2], "w"))
EOF
    expect_error "inconsistent rig" "rotation\|R" "$POISE" fit --tracks "$S/tracks.csv" \
        --rig "$T/badrig.json" --layout "$S/layout.json" -o "$T/bad.bvh"
else
    fail "synth/track: $(cat "$T/synth.err" "$T/track.err" 2>/dev/null)"
fi

"$POISE" fit --help | grep -q "usage: poise fit" && ok || fail "fit --help"
"$POISE" eval --help | grep -q "usage: poise eval" && ok || fail "eval --help"

echo "fit cli: $checks passed, $fails failed"
[ "$fails" -eq 0 ]
