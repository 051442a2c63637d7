/* Rig-map name heuristic: for rigs no preset knows.
 *
 * 1. Each joint name is split into lower-case tokens: at separators (_ - . space
 *    ':'), at lower->upper case changes and letter/digit changes, and runs of
 *    lower-case letters are segmented into known words ("lowerback" -> lower back,
 *    "lhand" -> l hand). A namespace ("mixamorig:") is dropped first.
 * 2. Tokens give a side (left/l/lf/lft, right/r/rt) and a part class: finger, toe,
 *    head top, foot, hand, forearm, upper arm, collar, shoulder (ambiguous), thigh,
 *    shin, neck, head, spine, pelvis, root.
 * 3. Chains are resolved by structure, never by rest-pose geometry:
 *    ankle = first foot-class joint of a side; knee = its nearest shin-class
 *    ancestor (else its parent); hip = the knee's nearest thigh-class ancestor
 *    (else its parent). Wrist = first hand-class joint of a side; elbow = nearest
 *    forearm-class ancestor; shoulder = nearest upper-arm ancestor, or an
 *    ambiguous "shoulder" when there is none; collar = the next collar-or-shoulder
 *    ancestor. Pelvis = the lowest common ancestor of the two hips; chest = that
 *    of the two collars (or shoulders); neck = the first neck-class joint below
 *    the chest on the way to the head; head = first head-class joint below the
 *    chest; abdomen = the first joint between pelvis and chest whose OFFSET is not
 *    zero. End sites: the tip of a head-top joint or the head; of the middle
 *    finger (else another non-thumb finger) or the hand; of a toe joint or the
 *    ankle.
 * The result is checked like any map; targets that would break nesting are left
 * unmapped. */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "poise/rigmap.h"
#include "rigmap_internal.h"

enum part {
    PART_OTHER = 0,
    PART_FINGER,
    PART_THUMB,
    PART_MIDDLE_FINGER,
    PART_TOE,
    PART_HEAD_TOP,
    PART_FOOT,
    PART_HAND,
    PART_FOREARM,
    PART_UPPER_ARM,
    PART_COLLAR,
    PART_SHOULDER, /* "shoulder": collar in some families, upper arm in others */
    PART_THIGH,
    PART_SHIN,
    PART_NECK,
    PART_HEAD,
    PART_SPINE,
    PART_PELVIS,
    PART_ROOT
};

enum { SIDE_NONE = -1, SIDE_L = 0, SIDE_R = 1 };

#define MAX_TOKENS 12
#define TOKEN_LEN 24

typedef struct tokens {
    int n;
    char t[MAX_TOKENS][TOKEN_LEN];
} tokens;

/* Words the segmenter knows (all-lower-case runs are split into these). */
static const char *const words[] = {
    "left",      "right",   "lft",     "rt",      "lf",       "l",     "r",        "up",
    "upper",     "low",     "lower",   "fore",    "arm",      "leg",   "thigh",    "shin",
    "calf",      "knee",    "foot",    "ankle",   "toe",      "toes",  "ball",     "base",
    "spine",     "chest",   "neck",    "head",    "top",      "end",   "clavicle", "collar",
    "shoulder",  "hip",     "hips",    "pelvis",  "root",     "hand",  "wrist",    "elbow",
    "finger",    "fingers", "thumb",   "index",   "middle",   "mid",   "ring",     "pinky",
    "little",    "back",    "joint",   "torso",   "abdomen",  "waist", "thorax",   "humerus",
    "radius",    "femur",   "tibia",   "forearm", "upperarm", "uparm", "lowarm",   "upleg",
    "lowleg",    "toebase", "headtop", "eye",     "jaw",      "site",  "bip",      "char",
    "character", "roll",    "twist",   "belly",   "body"};

static int is_word(const char *s, size_t n) {
    for (size_t i = 0; i < sizeof words / sizeof words[0]; i++)
        if (strlen(words[i]) == n && !strncmp(words[i], s, n)) return 1;
    return 0;
}

static void push(tokens *tk, const char *s, size_t n) {
    if (tk->n >= MAX_TOKENS || n == 0) return;
    if (n >= TOKEN_LEN) n = TOKEN_LEN - 1;
    for (size_t i = 0; i < n; i++)
        tk->t[tk->n][i] = (char)tolower((unsigned char)s[i]);
    tk->t[tk->n][n] = 0;
    tk->n++;
}

/* Splits a lower-case run into known words with the fewest pieces (dynamic
 * programming); pushes it whole when it cannot be split completely. */
static void push_segmented(tokens *tk, const char *s, size_t n) {
    enum { MAXN = 64 };
    if (n > MAXN) {
        push(tk, s, n);
        return;
    }
    int best[MAXN + 1], from[MAXN + 1];
    best[0] = 0;
    from[0] = -1; /* read when n == 0 */
    for (size_t i = 1; i <= n; i++) {
        best[i] = 1 << 20;
        from[i] = -1;
        for (size_t j = 0; j < i; j++)
            if (best[j] + 1 < best[i] && is_word(s + j, i - j)) {
                best[i] = best[j] + 1;
                from[i] = (int)j;
            }
    }
    if (from[n] < 0) {
        push(tk, s, n);
        return;
    }
    int cuts[MAXN + 1], ncuts = 0;
    for (int i = (int)n; i > 0; i = from[i])
        cuts[ncuts++] = i;
    int start = 0;
    for (int k = ncuts - 1; k >= 0; k--) {
        push(tk, s + start, (size_t)(cuts[k] - start));
        start = cuts[k];
    }
}

static void tokenize(const char *name, tokens *tk) {
    char low[256];
    tk->n = 0;
    const char *s = rigmap_base_name(name);
    size_t len = strlen(s);
    size_t i = 0;
    while (i < len) {
        unsigned char c = (unsigned char)s[i];
        if (!isalnum(c)) {
            i++;
            continue;
        }
        size_t j = i + 1;
        if (isdigit(c)) {
            while (j < len && isdigit((unsigned char)s[j]))
                j++;
            push(tk, s + i, j - i);
        } else if (isupper(c)) {
            /* "UpperArm" -> Upper; "LHip" -> L + Hip; "HTML" stays one run. */
            while (j < len && isupper((unsigned char)s[j]))
                j++;
            if (j - i > 1 && j < len && islower((unsigned char)s[j])) j--; /* L|Hip */
            if (j - i == 1) {
                while (j < len && islower((unsigned char)s[j]))
                    j++;
                size_t n = j - i < sizeof low ? j - i : sizeof low - 1;
                for (size_t k = 0; k < n; k++)
                    low[k] = (char)tolower((unsigned char)s[i + k]);
                push_segmented(tk, low, n);
            } else {
                push(tk, s + i, j - i);
            }
        } else {
            while (j < len && islower((unsigned char)s[j]))
                j++;
            push_segmented(tk, s + i, j - i);
        }
        i = j;
    }
}

static int has(const tokens *tk, const char *w) {
    for (int i = 0; i < tk->n; i++)
        if (!strcmp(tk->t[i], w)) return 1;
    return 0;
}

static int side_of(const tokens *tk) {
    if (has(tk, "left") || has(tk, "l") || has(tk, "lf") || has(tk, "lft")) return SIDE_L;
    if (has(tk, "right") || has(tk, "r") || has(tk, "rt")) return SIDE_R;
    return SIDE_NONE;
}

static enum part part_of(const tokens *tk, int side) {
    int up = has(tk, "up") || has(tk, "upper"), low = has(tk, "low") || has(tk, "lower");
    int arm = has(tk, "arm"), leg = has(tk, "leg");
    if (has(tk, "twist") || has(tk, "roll") || has(tk, "eye") || has(tk, "jaw")) return PART_OTHER;
    if (has(tk, "thumb")) return PART_THUMB;
    if (has(tk, "index") || has(tk, "ring") || has(tk, "pinky") || has(tk, "little") ||
        has(tk, "finger") || has(tk, "fingers"))
        return has(tk, "middle") ? PART_MIDDLE_FINGER : PART_FINGER;
    if (has(tk, "middle") || has(tk, "mid"))
        return has(tk, "hand") ? PART_MIDDLE_FINGER : PART_OTHER;
    if (has(tk, "toe") || has(tk, "toes") || has(tk, "toebase") || has(tk, "ball")) return PART_TOE;
    if (has(tk, "headtop") || (has(tk, "head") && (has(tk, "top") || has(tk, "end"))))
        return PART_HEAD_TOP;
    if (has(tk, "foot") || has(tk, "ankle")) return PART_FOOT;
    if (has(tk, "hand") || has(tk, "wrist")) return PART_HAND;
    if (has(tk, "forearm") || has(tk, "lowarm") || has(tk, "elbow") || has(tk, "radius") ||
        (arm && (low || has(tk, "fore"))))
        return PART_FOREARM;
    if (has(tk, "upperarm") || has(tk, "uparm") || has(tk, "humerus") || arm) return PART_UPPER_ARM;
    if (has(tk, "clavicle") || has(tk, "collar")) return PART_COLLAR;
    if (has(tk, "shoulder")) return side == SIDE_NONE ? PART_OTHER : PART_SHOULDER;
    if (has(tk, "thigh") || has(tk, "upleg") || has(tk, "femur") || (leg && up) ||
        (has(tk, "hip") && side != SIDE_NONE))
        return PART_THIGH;
    if (has(tk, "shin") || has(tk, "calf") || has(tk, "knee") || has(tk, "tibia") ||
        has(tk, "lowleg") || leg)
        return PART_SHIN;
    if (has(tk, "neck")) return PART_NECK;
    if (has(tk, "head")) return PART_HEAD;
    if (has(tk, "spine") || has(tk, "chest") || has(tk, "back") || has(tk, "torso") ||
        has(tk, "abdomen") || has(tk, "waist") || has(tk, "thorax") || has(tk, "belly"))
        return PART_SPINE;
    if (has(tk, "pelvis") || has(tk, "hips") || has(tk, "hip")) return PART_PELVIS;
    if (has(tk, "root")) return PART_ROOT;
    return PART_OTHER;
}

typedef struct classified {
    enum part part;
    int side;
} classified;

/* Nearest strict ancestor of j (stopping before `stop`, -1: no limit) whose part is
 * one of a or b on `side`. */
static int ancestor_of_part(const poise_clip *clip, const classified *cls, int j, enum part a,
                            enum part b, int side, int stop) {
    for (int p = clip->joints[j].parent; p >= 0 && p != stop; p = clip->joints[p].parent)
        if ((cls[p].part == a || cls[p].part == b) && cls[p].side == side) return p;
    return -1;
}

static int first_of_part(const poise_clip *clip, const classified *cls, enum part part, int side,
                         int below) {
    for (int j = 0; j < clip->njoints; j++)
        if (!clip->joints[j].is_end_site && cls[j].part == part && cls[j].side == side &&
            (below < 0 || rigmap_is_below(clip, j, below)))
            return j;
    return -1;
}

static int common_ancestor(const poise_clip *clip, int a, int b) {
    if (a < 0 || b < 0) return -1;
    for (int p = a; p >= 0; p = clip->joints[p].parent)
        if (p == b || rigmap_is_below(clip, b, p)) return p;
    return -1;
}

static int is_zero_offset(const poise_clip_joint *j) {
    return fabs(j->offset[0]) + fabs(j->offset[1]) + fabs(j->offset[2]) == 0;
}

static void map_leg(const poise_clip *clip, const classified *cls, int side, int *src) {
    int ankle = first_of_part(clip, cls, PART_FOOT, side, -1);
    if (ankle < 0) return;
    int knee = ancestor_of_part(clip, cls, ankle, PART_SHIN, PART_SHIN, side, -1);
    if (knee < 0) knee = clip->joints[ankle].parent;
    if (knee < 0) return;
    int hip = ancestor_of_part(clip, cls, knee, PART_THIGH, PART_THIGH, side, -1);
    if (hip < 0) hip = clip->joints[knee].parent;
    if (hip < 0) return;
    int off = side == SIDE_L ? 0 : POISE_HIP_R - POISE_HIP_L;
    src[POISE_HIP_L + off] = hip;
    src[POISE_KNEE_L + off] = knee;
    src[POISE_ANKLE_L + off] = ankle;
    int toe = first_of_part(clip, cls, PART_TOE, side, ankle);
    int tip = rigmap_tip(clip, toe >= 0 ? toe : ankle);
    src[POISE_RIGMAP_END(side == SIDE_L ? POISE_END_TOE_L : POISE_END_TOE_R)] = tip;
}

static void map_arm(const poise_clip *clip, const classified *cls, int side, int *src) {
    int wrist = first_of_part(clip, cls, PART_HAND, side, -1);
    if (wrist < 0) return;
    int elbow = ancestor_of_part(clip, cls, wrist, PART_FOREARM, PART_FOREARM, side, -1);
    if (elbow < 0) return;
    int shoulder = ancestor_of_part(clip, cls, elbow, PART_UPPER_ARM, PART_UPPER_ARM, side, -1);
    if (shoulder < 0)
        shoulder = ancestor_of_part(clip, cls, elbow, PART_SHOULDER, PART_SHOULDER, side, -1);
    if (shoulder < 0) return;
    /* Decided by structure: a "shoulder" above an upper arm is the clavicle. */
    int collar = ancestor_of_part(clip, cls, shoulder, PART_COLLAR, PART_SHOULDER, side, -1);
    int off = side == SIDE_L ? 0 : POISE_COLLAR_R - POISE_COLLAR_L;
    src[POISE_COLLAR_L + off] = collar;
    src[POISE_SHOULDER_L + off] = shoulder;
    src[POISE_ELBOW_L + off] = elbow;
    src[POISE_WRIST_L + off] = wrist;
    int finger = first_of_part(clip, cls, PART_MIDDLE_FINGER, side, wrist);
    if (finger < 0) finger = first_of_part(clip, cls, PART_FINGER, side, wrist);
    /* Tip of the middle finger (else of the first non-thumb finger joint): follow
     * its chain to the end. */
    while (finger >= 0) {
        int next = -1;
        for (int k = finger + 1; k < clip->njoints && next < 0; k++)
            if (clip->joints[k].parent == finger && !clip->joints[k].is_end_site) next = k;
        if (next < 0) break;
        finger = next;
    }
    src[POISE_RIGMAP_END(side == SIDE_L ? POISE_END_HAND_L : POISE_END_HAND_R)] =
        rigmap_tip(clip, finger >= 0 ? finger : wrist);
}

int poise_rigmap_heuristic(const poise_clip *clip, poise_rigmap *map) {
    poise_rigmap_clear(map);
    map->method = "heuristic";
    if (clip->njoints <= 0) return 0;
    classified cls_stack[256];
    classified *cls = cls_stack;
    classified *heap = NULL;
    if (clip->njoints > 256) {
        heap = (classified *)calloc((size_t)clip->njoints, sizeof *heap);
        if (!heap) return 0;
        cls = heap;
    }
    for (int j = 0; j < clip->njoints; j++) {
        tokens tk;
        tokenize(clip->joints[j].name, &tk);
        cls[j].side = side_of(&tk);
        cls[j].part = clip->joints[j].is_end_site ? PART_OTHER : part_of(&tk, cls[j].side);
    }
    int src[POISE_RIGMAP_TARGET_COUNT];
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++)
        src[t] = POISE_RIGMAP_NONE;
    map_leg(clip, cls, SIDE_L, src);
    map_leg(clip, cls, SIDE_R, src);
    map_arm(clip, cls, SIDE_L, src);
    map_arm(clip, cls, SIDE_R, src);

    int pelvis = common_ancestor(clip, src[POISE_HIP_L], src[POISE_HIP_R]);
    if (pelvis < 0) pelvis = first_of_part(clip, cls, PART_PELVIS, SIDE_NONE, -1);
    if (pelvis < 0) pelvis = 0;
    src[POISE_PELVIS] = pelvis;
    int cl = src[POISE_COLLAR_L] >= 0 ? src[POISE_COLLAR_L] : src[POISE_SHOULDER_L];
    int cr = src[POISE_COLLAR_R] >= 0 ? src[POISE_COLLAR_R] : src[POISE_SHOULDER_R];
    int chest = common_ancestor(clip, cl, cr);
    if (chest == pelvis || (chest >= 0 && !rigmap_is_below(clip, chest, pelvis))) chest = -1;
    src[POISE_CHEST] = chest;
    int spine_base = chest >= 0 ? chest : pelvis;
    int head = first_of_part(clip, cls, PART_HEAD, SIDE_NONE, spine_base);
    src[POISE_HEAD] = head;
    if (head >= 0) {
        /* The first neck joint below the chest on the way to the head. */
        int neck = -1;
        for (int p = clip->joints[head].parent; p >= 0 && p != spine_base;
             p = clip->joints[p].parent)
            if (cls[p].part == PART_NECK) neck = p;
        src[POISE_NECK] = neck;
        int top = first_of_part(clip, cls, PART_HEAD_TOP, SIDE_NONE, head);
        src[POISE_RIGMAP_END(POISE_END_HEAD)] = rigmap_tip(clip, top >= 0 ? top : head);
    }
    if (chest >= 0) {
        int abdomen = -1;
        for (int p = clip->joints[chest].parent; p >= 0 && p != pelvis; p = clip->joints[p].parent)
            if (!is_zero_offset(&clip->joints[p])) abdomen = p;
        src[POISE_ABDOMEN] = abdomen;
    }
    free(heap);

    /* Accept targets in canonical order, each only where it keeps the map
     * consistent; end sites only when they add a point beyond their parent. */
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++) {
        if (src[t] < 0) continue;
        map->source[t] = src[t];
        if (poise_rigmap_check(clip, map, NULL)) map->source[t] = POISE_RIGMAP_NONE;
    }
    int n = 0;
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        n += map->source[j] != POISE_RIGMAP_NONE;
    return n;
}
