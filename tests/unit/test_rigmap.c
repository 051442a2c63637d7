/* Rig maps: presets on every real clip in $POISE_DATA (the right preset, the right
 * joints, a plausible height), the LeftShoulder ambiguity decided by structure,
 * the name heuristic on renamed rigs, JSON overrides and their errors, the
 * consistency check, and the height estimate on skeletons of known size. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/bvh.h"
#include "poise/rigmap.h"

static const char *data;

typedef struct data_file {
    const char *path;
    const char *preset;
} data_file;

#define BANDAI1 "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
#define BANDAI2 "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-2/data/"
static const data_file files[] = {
    {BANDAI1 "dataset-1_bow_normal_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_bow_old_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_bow_proud_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_bow_tired_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_walk_normal_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_walk_old_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_walk_tired_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_walk_proud_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_guide_normal_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_guide_old_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_byebye_happy_001.bvh", "bandai"},
    {BANDAI1 "dataset-1_respond_normal_001.bvh", "bandai"},
    {BANDAI2 "dataset-2_raise-up-both-hands_normal_001.bvh", "bandai"},
    {BANDAI2 "dataset-2_raise-up-right-hand_elderly_001.bvh", "bandai"},
    {BANDAI2 "dataset-2_wave-left-hand_exhausted_001.bvh", "bandai"},
    {BANDAI2 "dataset-2_walk_elderly_001.bvh", "bandai"},
    {BANDAI2 "dataset-2_walk-turn-left_normal_001.bvh", "bandai"},
    {"cmu-bvh11/resources/131_01.bvh", "cmu-3dsmax"},
    {"cmu-bvh11/resources/scaled_131_01.bvh", "cmu-3dsmax"},
    {"assimp-testmodels/test/models/BVH/01_01.bvh", "cmu-motionbuilder"},
    {"bvh-python/tests/test_freebvh.bvh", "mixamo"},
    {"bvhio/bvhio/tests/example.bvh", "biovision"},
};
#define NFILES ((int)(sizeof files / sizeof files[0]))

/* What each family's map must say, (canonical, source) pairs; NULL source means
 * "unmapped". Names compared after the namespace. */
typedef struct expect {
    const char *preset;
    const char *pairs[24][2];
} expect;

static const expect expects[] = {
    {"bandai",
     {{"pelvis", "Hips"},
      {"abdomen", "Spine"},
      {"chest", "Chest"},
      {"neck", "Neck"},
      {"head", "Head"},
      {"collar_l", "Shoulder_L"},
      {"shoulder_l", "UpperArm_L"},
      {"elbow_l", "LowerArm_L"},
      {"wrist_l", "Hand_L"},
      {"collar_r", "Shoulder_R"},
      {"shoulder_r", "UpperArm_R"},
      {"hip_l", "UpperLeg_L"},
      {"knee_l", "LowerLeg_L"},
      {"ankle_l", "Foot_L"},
      {"ankle_r", "Foot_R"},
      {NULL, NULL}}},
    {"cmu-motionbuilder",
     {{"pelvis", "Hips"},
      {"abdomen", "Spine"},
      {"chest", "Spine1"},
      {"neck", "Neck"},
      {"head", "Head"},
      {"collar_l", "LeftShoulder"}, /* the clavicle here */
      {"shoulder_l", "LeftArm"},
      {"elbow_l", "LeftForeArm"},
      {"wrist_l", "LeftHand"},
      {"collar_r", "RightShoulder"},
      {"shoulder_r", "RightArm"},
      {"hip_l", "LeftUpLeg"},
      {"knee_l", "LeftLeg"},
      {"ankle_l", "LeftFoot"},
      {"head_top", "Head_end"},
      {"hand_l", "LFingers_end"},
      {"toe_l", "LeftToeBase_end"},
      {NULL, NULL}}},
    {"cmu-3dsmax",
     {{"pelvis", "Hips"},
      {"abdomen", "Chest"},
      {"chest", "Chest2"},
      {"neck", "lowerneck"},
      {"collar_l", "LeftCollar"},
      {"shoulder_l", "LeftShoulder"}, /* the upper arm here */
      {"elbow_l", "LeftElbow"},
      {"wrist_l", "LeftWrist"},
      {"shoulder_r", "RightShoulder"},
      {"hip_l", "LeftHip"},
      {"knee_l", "LeftKnee"},
      {"ankle_l", "LeftAnkle"},
      {"toe_r", "RightToe_end"},
      {NULL, NULL}}},
    {"mixamo",
     {{"pelvis", "Hips"},
      {"abdomen", "Spine"},
      {"chest", "Spine2"},
      {"neck", "Neck"},
      {"head", "Head"},
      {"collar_l", "LeftShoulder"},
      {"shoulder_l", "LeftArm"},
      {"elbow_l", "LeftForeArm"},
      {"wrist_l", "LeftHand"},
      {"hip_r", "RightUpLeg"},
      {"knee_r", "RightLeg"},
      {"ankle_r", "RightFoot"},
      {"head_top", "HeadTop_End"},
      {"hand_l", "LeftHandMiddle3_end"},
      {"toe_l", "LeftToeBase_end"},
      {NULL, NULL}}},
    {"biovision",
     {{"pelvis", "Hips"},
      {"abdomen", NULL},
      {"chest", "Chest"},
      {"collar_l", "LeftCollar"},
      {"shoulder_l", "LeftUpArm"},
      {"elbow_l", "LeftLowArm"},
      {"wrist_l", "LeftHand"},
      {"shoulder_r", "RightUpArm"},
      {"hip_l", "LeftUpLeg"},
      {"knee_l", "LeftLowLeg"},
      {"ankle_l", "LeftFoot"},
      {"toe_l", "LeftFoot_end"},
      {NULL, NULL}}},
};

static const char *mapped_name(const poise_clip *clip, const poise_rigmap *map, int t) {
    int s = map->source[t];
    if (s < 0) return NULL;
    const char *n = clip->joints[s].name, *colon = strrchr(n, ':');
    return colon ? colon + 1 : n;
}

static void check_expectations(const char *file, const poise_clip *clip, const poise_rigmap *map) {
    for (size_t i = 0; i < sizeof expects / sizeof expects[0]; i++) {
        if (strcmp(expects[i].preset, map->method)) continue;
        for (int k = 0; expects[i].pairs[k][0]; k++) {
            int t = poise_rigmap_target_from_name(expects[i].pairs[k][0]);
            const char *want = expects[i].pairs[k][1], *got = mapped_name(clip, map, t);
            CHECK(t >= 0, "target %s", expects[i].pairs[k][0]);
            CHECK(want ? got && !strcmp(got, want) : got == NULL, "%s: %s -> %s, want %s", file,
                  expects[i].pairs[k][0], got ? got : "(none)", want ? want : "(none)");
        }
    }
}

static int read_clip(const char *path, poise_clip *clip) {
    poise_error err;
    poise_clip_init(clip);
    if (poise_bvh_read(path, NULL, clip, &err)) {
        CHECK(0, "read %s: %s", path, err.message);
        return -1;
    }
    return 0;
}

static int parse_clip(const char *text, poise_clip *clip) {
    poise_error err;
    poise_clip_init(clip);
    poise_bvh_read_options opt;
    poise_bvh_read_options_default(&opt);
    opt.unit = POISE_UNIT_M;
    if (poise_bvh_parse(text, strlen(text), "inline.bvh", &opt, clip, &err)) {
        CHECK(0, "parse: %s", err.message);
        return -1;
    }
    return 0;
}

/* Every real clip: the expected preset, the expected joints, the heuristic agreeing
 * with the preset, every canonical joint mapped (except where a family lacks it),
 * and a height between 1.2 and 2.1 m. */
static void test_data_presets(void) {
    for (int i = 0; i < NFILES; i++) {
        poise_clip clip;
        if (read_clip(check_path(data, files[i].path), &clip)) continue;
        const char *base = strrchr(files[i].path, '/') + 1;
        poise_rigmap map, heur;
        int n = poise_rigmap_guess(&clip, &map);
        CHECK(map.is_preset && !strcmp(map.method, files[i].preset), "%s: preset %s, want %s", base,
              map.method, files[i].preset);
        CHECK(!poise_rigmap_check(&clip, &map, NULL), "%s: map consistent", base);
        int expected_joints =
            strcmp(files[i].preset, "biovision") ? POISE_JOINT_COUNT : POISE_JOINT_COUNT - 1;
        CHECK(n == expected_joints, "%s: %d canonical joints mapped, want %d", base, n,
              expected_joints);
        check_expectations(base, &clip, &map);

        poise_rigmap_heuristic(&clip, &heur);
        int agree = 0;
        for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++)
            agree += heur.source[t] == map.source[t];
        CHECK(agree == POISE_RIGMAP_TARGET_COUNT,
              "%s: heuristic agrees with the preset on %d of %d", base, agree,
              POISE_RIGMAP_TARGET_COUNT);

        poise_rigmap_height h;
        poise_error err;
        int rc = poise_rigmap_height_m(&clip, &map, &h, &err);
        CHECK(rc == 0, "%s: height: %s", base, err.message);
        CHECK(h.height_m >= 1.2 && h.height_m <= 2.1, "%s: height %.3f m", base, h.height_m);
        check_note("%-48s %-18s unit %-3s height %.3f m (%s; legs estimate %.3f m) heuristic "
                   "%d/%d",
                   base, map.method, poise_unit_name(clip.unit), h.height_m, h.source, h.legs_m,
                   agree, POISE_RIGMAP_TARGET_COUNT);
        poise_clip_free(&clip);
    }
}

/* "LeftShoulder" decided by structure: below LeftCollar it is the upper arm; with an
 * upper-arm child (LeftArm) it is the clavicle. Both for presets and the heuristic. */
static const char *arm_rig(const char *collar, const char *upper, const char *fore,
                           const char *hand, char *buf, size_t cap) {
    snprintf(buf, cap,
             "HIERARCHY\nROOT Hips\n{\nOFFSET 0 1 0\nCHANNELS 6 Xposition Yposition Zposition "
             "Zrotation Xrotation Yrotation\n"
             "JOINT Chest\n{\nOFFSET 0 0.3 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT Neck\n{\nOFFSET 0 0.2 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT Head\n{\nOFFSET 0 0.1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "End Site\n{\nOFFSET 0 0.2 0\n}\n}\n}\n"
             "JOINT Left%s\n{\nOFFSET 0.05 0.2 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT Left%s\n{\nOFFSET 0.15 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT Left%s\n{\nOFFSET 0.3 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT Left%s\n{\nOFFSET 0.25 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "End Site\n{\nOFFSET 0.1 0 0\n}\n}\n}\n}\n}\n"
             "JOINT Right%s\n{\nOFFSET -0.05 0.2 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT Right%s\n{\nOFFSET -0.15 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT Right%s\n{\nOFFSET -0.3 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT Right%s\n{\nOFFSET -0.25 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "End Site\n{\nOFFSET -0.1 0 0\n}\n}\n}\n}\n}\n}\n"
             "JOINT LeftUpLeg\n{\nOFFSET 0.1 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT LeftLowLeg\n{\nOFFSET 0 -0.45 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT LeftFoot\n{\nOFFSET 0 -0.45 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "End Site\n{\nOFFSET 0 -0.1 0.1\n}\n}\n}\n}\n"
             "JOINT RightUpLeg\n{\nOFFSET -0.1 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT RightLowLeg\n{\nOFFSET 0 -0.45 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "JOINT RightFoot\n{\nOFFSET 0 -0.45 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
             "End Site\n{\nOFFSET 0 -0.1 0.1\n}\n}\n}\n}\n}\n"
             "MOTION\nFrames: 1\nFrame Time: 0.04\n",
             collar, upper, fore, hand, collar, upper, fore, hand);
    size_t len = strlen(buf);
    /* 6 root + 3 per joint (4 spine/head... counted: Chest Neck Head, 8 arm, 6 leg). */
    int nvalues = 6 + 3 * (3 + 8 + 6);
    for (int i = 0; i < nvalues && len + 3 < cap; i++) {
        buf[len++] = i == 1 ? '1' : '0';
        buf[len++] = i + 1 < nvalues ? ' ' : '\n';
    }
    buf[len] = 0;
    return buf;
}

static void expect_arm(const char *label, const char *text, const char *collar, const char *upper,
                       const char *preset) {
    poise_clip clip;
    if (parse_clip(text, &clip)) return;
    poise_rigmap map, heur;
    poise_rigmap_guess(&clip, &map);
    poise_rigmap_heuristic(&clip, &heur);
    const char *c = mapped_name(&clip, &map, POISE_COLLAR_L);
    const char *u = mapped_name(&clip, &map, POISE_SHOULDER_L);
    CHECK(!strcmp(map.method, preset), "%s: method %s, want %s", label, map.method, preset);
    CHECK(c && !strcmp(c, collar), "%s: collar_l -> %s, want %s", label, c ? c : "-", collar);
    CHECK(u && !strcmp(u, upper), "%s: shoulder_l -> %s, want %s", label, u ? u : "-", upper);
    CHECK(heur.source[POISE_COLLAR_L] == map.source[POISE_COLLAR_L] &&
              heur.source[POISE_SHOULDER_L] == map.source[POISE_SHOULDER_L] &&
              heur.source[POISE_SHOULDER_R] == map.source[POISE_SHOULDER_R],
          "%s: heuristic decides the shoulder the same way", label);
    check_note("%s: collar_l <- %s, shoulder_l <- %s (%s)", label, c ? c : "-", u ? u : "-",
               map.method);
    poise_clip_free(&clip);
}

static void test_shoulder_ambiguity(void) {
    static char buf[8192];
    expect_arm("Biovision classic",
               arm_rig("Collar", "Shoulder", "Elbow", "Wrist", buf, sizeof buf), "LeftCollar",
               "LeftShoulder", "biovision");
    expect_arm("Biovision bvhio", arm_rig("Collar", "UpArm", "LowArm", "Hand", buf, sizeof buf),
               "LeftCollar", "LeftUpArm", "biovision");
    /* Shoulder -> Arm -> ForeArm without the CMU or Mixamo signatures: no preset,
     * the heuristic must still see LeftShoulder as the clavicle. */
    expect_arm("shoulder above arm", arm_rig("Shoulder", "Arm", "ForeArm", "Hand", buf, sizeof buf),
               "LeftShoulder", "LeftArm", "heuristic");
}

static int rename_joint(poise_clip *clip, const char *from, const char *to) {
    int j = poise_clip_find_joint(clip, from);
    CHECK(j >= 0, "joint %s to rename", from);
    if (j < 0) return -1;
    char *n = malloc(strlen(to) + 1);
    if (!n) return -1;
    memcpy(n, to, strlen(to) + 1);
    free(clip->joints[j].name);
    clip->joints[j].name = n;
    return 0;
}

/* The heuristic on copies of real clips renamed to other conventions: it must find
 * the same joints as the original's preset, and no preset may claim them. */
static void renamed(const char *label, const char *file, const char *const (*names)[2]) {
    poise_clip clip, copy;
    if (read_clip(check_path(data, file), &clip)) return;
    poise_error err;
    if (poise_clip_copy(&copy, &clip, &err)) {
        CHECK(0, "copy: %s", err.message);
        poise_clip_free(&clip);
        return;
    }
    for (int i = 0; names[i][0]; i++)
        rename_joint(&copy, names[i][0], names[i][1]);
    poise_rigmap want, got;
    poise_rigmap_guess(&clip, &want);
    int n = poise_rigmap_guess(&copy, &got);
    CHECK(!strcmp(got.method, "heuristic"), "%s: mapped by %s, want the heuristic", label,
          got.method);
    int agree = 0;
    for (int t = 0; t < POISE_JOINT_COUNT; t++) {
        agree += got.source[t] == want.source[t];
        CHECK(got.source[t] == want.source[t], "%s: %s -> %s, want %s", label,
              poise_rigmap_target_name(t),
              got.source[t] >= 0 ? copy.joints[got.source[t]].name : "-",
              want.source[t] >= 0 ? copy.joints[want.source[t]].name : "-");
    }
    check_note("%s: heuristic mapped %d joints, %d/%d as the preset did on the original", label, n,
               agree, POISE_JOINT_COUNT);
    poise_clip_free(&copy);
    poise_clip_free(&clip);
}

static void test_heuristic_renamed(void) {
    /* Bandai renamed to Unreal mannequin names. */
    static const char *const ue[][2] = {{"joint_Root", "root"},
                                        {"Hips", "pelvis"},
                                        {"Spine", "spine_01"},
                                        {"Chest", "spine_02"},
                                        {"Neck", "neck_01"},
                                        {"Head", "head"},
                                        {"Shoulder_L", "clavicle_l"},
                                        {"UpperArm_L", "upperarm_l"},
                                        {"LowerArm_L", "lowerarm_l"},
                                        {"Hand_L", "hand_l"},
                                        {"Shoulder_R", "clavicle_r"},
                                        {"UpperArm_R", "upperarm_r"},
                                        {"LowerArm_R", "lowerarm_r"},
                                        {"Hand_R", "hand_r"},
                                        {"UpperLeg_L", "thigh_l"},
                                        {"LowerLeg_L", "calf_l"},
                                        {"Foot_L", "foot_l"},
                                        {"Toes_L", "ball_l"},
                                        {"UpperLeg_R", "thigh_r"},
                                        {"LowerLeg_R", "calf_r"},
                                        {"Foot_R", "foot_r"},
                                        {"Toes_R", "ball_r"},
                                        {NULL, NULL}};
    renamed("Bandai as Unreal mannequin", BANDAI1 "dataset-1_walk_normal_001.bvh", ue);
    /* CMU 3dsMax renamed to 3ds Max Biped names. */
    static const char *const biped[][2] = {{"Hips", "Bip01 Pelvis"},
                                           {"LHipJoint", "Bip01 L Hip Offset"},
                                           {"LeftHip", "Bip01 L Thigh"},
                                           {"LeftKnee", "Bip01 L Calf"},
                                           {"LeftAnkle", "Bip01 L Foot"},
                                           {"LeftToe", "Bip01 L Toe0"},
                                           {"RHipJoint", "Bip01 R Hip Offset"},
                                           {"RightHip", "Bip01 R Thigh"},
                                           {"RightKnee", "Bip01 R Calf"},
                                           {"RightAnkle", "Bip01 R Foot"},
                                           {"RightToe", "Bip01 R Toe0"},
                                           {"lowerback", "Bip01 Spine"},
                                           {"Chest", "Bip01 Spine1"},
                                           {"Chest2", "Bip01 Spine2"},
                                           {"lowerneck", "Bip01 Neck"},
                                           {"Neck", "Bip01 Neck1"},
                                           {"Head", "Bip01 Head"},
                                           {"LeftCollar", "Bip01 L Clavicle"},
                                           {"LeftShoulder", "Bip01 L UpperArm"},
                                           {"LeftElbow", "Bip01 L Forearm"},
                                           {"LeftWrist", "Bip01 L Hand"},
                                           {"lhand", "Bip01 L Palm"},
                                           {"RightCollar", "Bip01 R Clavicle"},
                                           {"RightShoulder", "Bip01 R UpperArm"},
                                           {"RightElbow", "Bip01 R Forearm"},
                                           {"RightWrist", "Bip01 R Hand"},
                                           {"rhand", "Bip01 R Palm"},
                                           {NULL, NULL}};
    renamed("CMU 3dsMax as 3ds Max Biped", "cmu-bvh11/resources/131_01.bvh", biped);
    /* CMU MotionBuilder with a character prefix (not a namespace) and other case. */
    static const char *const prefixed[][2] = {{"Hips", "Character1_Hips"},
                                              {"LHipJoint", "Character1_LHipJoint"},
                                              {"LeftUpLeg", "Character1_LeftUpLeg"},
                                              {"LeftLeg", "Character1_LeftLeg"},
                                              {"LeftFoot", "Character1_LeftFoot"},
                                              {"RHipJoint", "Character1_RHipJoint"},
                                              {"RightUpLeg", "Character1_RightUpLeg"},
                                              {"RightLeg", "Character1_RightLeg"},
                                              {"RightFoot", "Character1_RightFoot"},
                                              {"LowerBack", "Character1_LowerBack"},
                                              {"Spine", "Character1_Spine"},
                                              {"Spine1", "Character1_Spine1"},
                                              {"Neck", "Character1_Neck"},
                                              {"Neck1", "Character1_Neck1"},
                                              {"Head", "Character1_Head"},
                                              {"LeftShoulder", "Character1_LeftShoulder"},
                                              {"LeftArm", "Character1_LeftArm"},
                                              {"LeftForeArm", "Character1_LeftForeArm"},
                                              {"LeftHand", "Character1_LeftHand"},
                                              {"RightShoulder", "Character1_RightShoulder"},
                                              {"RightArm", "Character1_RightArm"},
                                              {"RightForeArm", "Character1_RightForeArm"},
                                              {"RightHand", "Character1_RightHand"},
                                              {NULL, NULL}};
    renamed("CMU MotionBuilder with Character1_ prefix",
            "assimp-testmodels/test/models/BVH/01_01.bvh", prefixed);
}

static void test_json(void) {
    poise_clip clip;
    if (read_clip(check_path(data, "assimp-testmodels/test/models/BVH/01_01.bvh"), &clip)) return;
    poise_rigmap map;
    poise_error err;
    const char *ok = "{\"base\": \"auto\", \"map\": {\"neck\": \"Neck1\", \"head_top\": null}}";
    int rc = poise_rigmap_parse(ok, strlen(ok), "ok.json", &clip, &map, &err);
    CHECK(rc == 0, "override parses: %s", rc ? err.message : "");
    if (!rc) {
        CHECK(!strcmp(map.method, "cmu-motionbuilder") && map.overrides == 2,
              "base preset kept (%s), 2 overrides (%d)", map.method, map.overrides);
        const char *neck = mapped_name(&clip, &map, POISE_NECK);
        CHECK(neck && !strcmp(neck, "Neck1"), "neck overridden to Neck1 (%s)", neck ? neck : "-");
        CHECK(map.source[POISE_RIGMAP_END(POISE_END_HEAD)] == POISE_RIGMAP_NONE,
              "head_top unmapped");
        CHECK(map.source[POISE_CHEST] == poise_clip_find_joint(&clip, "Spine1"), "others kept");
    }
    const char *none = "{\"base\": \"none\", \"map\": {\"pelvis\": \"Hips\", \"hip_l\": "
                       "\"LeftUpLeg\"}}";
    rc = poise_rigmap_parse(none, strlen(none), "none.json", &clip, &map, &err);
    int unmapped[POISE_JOINT_COUNT];
    CHECK(rc == 0 && poise_rigmap_unmapped_joints(&map, unmapped) == POISE_JOINT_COUNT - 2 &&
              !strcmp(map.method, "file"),
          "base none: only the two given joints mapped");

    /* Errors, each with the message a user needs. */
    static const struct {
        const char *text, *want;
    } bad[] = {
        {"{\"map\": {\n  \"neck\": \"Neck1\",\n  \"head\" \"Head\"}}", "bad.json:3:"},
        {"{\"map\": {\"elbow_x\": \"LeftArm\"}}", "'elbow_x' is not a canonical joint"},
        {"{\"map\": {\"neck\": \"NoSuchJoint\"}}", "'NoSuchJoint': the clip has no joint"},
        {"{\"map\": {\"neck\": 3}}", "expected a source joint name"},
        {"{\"mapp\": {}}", "unknown key 'mapp'"},
        {"{\"base\": \"bandai\"}", "preset bandai: no joint"},
        {"{\"base\": \"nonesuch\"}", "unknown rig-map preset 'nonesuch'"},
        {"{\"map\": {\"knee_l\": \"LeftArm\"}}", "is not below hip_l"},
        {"{\"map\": {\"neck\": \"Spine\"}}", "is not below chest"},
        {"{\"map\": {\"hip_l\": \"LeftArm\", \"knee_l\": null, \"ankle_l\": null, "
         "\"toe_l\": null}}",
         "plays both"},
        {"[1, 2]", "expected a JSON object"},
        {"{\"map\": {\"neck\": \"Neck1\", \"neck\": \"Neck\"}}", "bad.json:1:"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        poise_rigmap before = map;
        rc = poise_rigmap_parse(bad[i].text, strlen(bad[i].text), "bad.json", &clip, &map, &err);
        CHECK(rc != 0 && strstr(err.message, bad[i].want), "bad map %zu: '%s' (want '%s')", i,
              rc ? err.message : "accepted", bad[i].want);
        CHECK(!memcmp(&before, &map, sizeof map), "bad map %zu leaves the map untouched", i);
        if (i == 0) check_note("syntax error reported as: %s", err.message);
    }

    /* The example shipped with the docs applies to the clip it was written for. */
    const char *src = check_env("POISE_SOURCE_DIR");
    rc = poise_rigmap_load(check_path(src, "docs/examples/rigmap-cmu-motionbuilder.json"), &clip,
                           &map, &err);
    CHECK(rc == 0, "docs example loads: %s", rc ? err.message : "");
    if (!rc) {
        const char *neck = mapped_name(&clip, &map, POISE_NECK);
        CHECK(neck && !strcmp(neck, "Neck1"), "docs example sets neck to Neck1");
    }
    rc = poise_rigmap_load("/nonexistent/map.json", &clip, &map, &err);
    CHECK(rc != 0 && strstr(err.message, "/nonexistent/map.json"), "missing file named: %s",
          err.message);
    poise_clip_free(&clip);
}

static void test_check(void) {
    static char buf[8192];
    poise_clip clip;
    if (parse_clip(arm_rig("Collar", "UpArm", "LowArm", "Hand", buf, sizeof buf), &clip)) return;
    poise_rigmap map;
    poise_rigmap_guess(&clip, &map);
    poise_error err;
    CHECK(!poise_rigmap_check(&clip, &map, &err), "guessed map consistent");
    poise_rigmap bad = map;
    bad.source[POISE_ELBOW_L] = bad.source[POISE_SHOULDER_L];
    CHECK(poise_rigmap_check(&clip, &bad, &err) && strstr(err.message, "not below"),
          "elbow on the shoulder's joint: %s", err.message);
    bad = map;
    bad.source[POISE_HEAD] = poise_clip_find_joint(&clip, "Head_end");
    CHECK(poise_rigmap_check(&clip, &bad, &err) && strstr(err.message, "End Site"),
          "canonical joint on an End Site: %s", err.message);
    bad = map;
    bad.source[POISE_KNEE_L] = clip.njoints + 3;
    CHECK(poise_rigmap_check(&clip, &bad, &err) && strstr(err.message, "not in the clip"),
          "index out of range: %s", err.message);
    int idx[POISE_JOINT_COUNT];
    int n = poise_rigmap_unmapped_joints(&map, idx);
    CHECK(n == 1 && idx[0] == POISE_ABDOMEN, "one spine joint: abdomen unmapped (%d)", n);
    CHECK(poise_rigmap_from_preset(&clip, "bandai", &map, &err) != 0 &&
              strstr(err.message, "preset bandai"),
          "non-matching preset refused: %s", err.message);
    poise_clip_free(&clip);
}

/* Height on a skeleton of known size: standing at rest (T-pose arms), 1 frame.
 * Top (head End Site) at 1 + 0.3 + 0.2 + 0.1 + 0.2 = 1.8 m; feet (toe End Sites) at
 * 1 - 0.45 - 0.45 - 0.1 = 0.0 m. */
static void test_height(void) {
    static char buf[8192];
    poise_clip clip;
    if (parse_clip(arm_rig("Collar", "UpArm", "LowArm", "Hand", buf, sizeof buf), &clip)) return;
    poise_rigmap map;
    poise_rigmap_guess(&clip, &map);
    poise_rigmap_height h;
    poise_error err;
    CHECK(!poise_rigmap_height_m(&clip, &map, &h, &err), "height: %s", err.message);
    CHECK_NEAR(h.height_m, 1.8, 1e-9, "standing skeleton 1.8 m");
    CHECK(!strcmp(h.source, "head_top"), "measured to the head top (%s)", h.source);

    /* Lie it down in its only frame (root rotated 90 degrees about Z) and keep a rest
     * pose that is not upright either (tilt the leg offsets): nothing upright is
     * measured, so the estimate falls back to the legs, (0.45 + 0.45) / 0.491. */
    clip.motion[clip.joints[0].first_channel + 3] = 90; /* Zrotation of the root */
    int lu = poise_clip_find_joint(&clip, "LeftLowLeg"),
        ru = poise_clip_find_joint(&clip, "RightLowLeg");
    clip.joints[lu].offset[0] = clip.joints[ru].offset[0] = 0.45;
    clip.joints[lu].offset[1] = clip.joints[ru].offset[1] = 0;
    CHECK(!poise_rigmap_height_m(&clip, &map, &h, &err), "height lying: %s", err.message);
    double leg = 0.45 + 0.45;
    CHECK_NEAR(h.legs_m, leg / 0.491, 1e-9, "leg estimate");
    CHECK(!strcmp(h.source, "legs") && h.height_m == h.legs_m, "lying clip: height from legs (%s)",
          h.source);
    check_note("lying skeleton: measured %.3f m rejected, legs estimate %.3f m", h.measured_m,
               h.legs_m);

    /* Without a head End Site the crown is added to the head joint: remove the end
     * site from the map. Standing again (root rotation 0, legs straight). */
    clip.motion[clip.joints[0].first_channel + 3] = 0;
    clip.joints[lu].offset[0] = clip.joints[ru].offset[0] = 0;
    clip.joints[lu].offset[1] = clip.joints[ru].offset[1] = -0.45;
    map.source[POISE_RIGMAP_END(POISE_END_HEAD)] = POISE_RIGMAP_NONE;
    CHECK(!poise_rigmap_height_m(&clip, &map, &h, &err), "height no head top: %s", err.message);
    CHECK_NEAR(h.height_m, 1.6 + 0.10 * leg / 0.491, 1e-9, "head joint 1.6 m plus crown");
    CHECK(!strcmp(h.source, "head+crown"), "source head+crown (%s)", h.source);
    poise_clip_free(&clip);
}

int main(void) {
    data = check_env("POISE_DATA");
    test_data_presets();
    test_shoulder_ambiguity();
    test_heuristic_renamed();
    test_json();
    test_check();
    test_height();
    return check_done();
}
