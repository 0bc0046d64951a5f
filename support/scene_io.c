/* scene_io.c - see scene_io.h. The text format:
 *
 *   bezierrt-scene 1
 *   name single hair                      (optional, the rest of the line)
 *   camera ex ey ez  lx ly lz  ux uy uz  fov_y_degrees
 *   strand N                              (N >= 1 segments; then 3N + 1 lines)
 *   x y z r                               (control points; consecutive segments share one)
 *
 * `#` starts a comment line. Every refusal names the file, the line and the field. */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "scene_io.h"

#define ERR(...) (snprintf(err, errcap, __VA_ARGS__), -1)

void brt_scene_data_init(brt_scene_data *s, const char *name)
{
    memset(s, 0, sizeof *s);
    snprintf(s->name, sizeof s->name, "%s", name ? name : "");
    s->strand_first = calloc(1, sizeof *s->strand_first);
    s->strand_cap = s->strand_first ? 1 : 0;
}

void brt_scene_data_free(brt_scene_data *s)
{
    free(s->curves);
    free(s->ends);
    free(s->strand_first);
    memset(s, 0, sizeof *s);
}

/* Room for nseg segments and nstrands strands (strand_first holds nstrands + 1 offsets);
 * capacities double. */
static int reserve(brt_scene_data *s, size_t nseg, size_t nstrands)
{
    if (nseg > s->seg_cap) {
        size_t cap = s->seg_cap ? s->seg_cap : 64;
        while (cap < nseg)
            cap *= 2;
        brt_curve *c = realloc(s->curves, cap * sizeof *c);
        if (!c)
            return -1;
        s->curves = c;
        uint8_t *e = realloc(s->ends, cap);
        if (!e)
            return -1;
        s->ends = e;
        s->seg_cap = cap;
    }
    if (nstrands + 1 > s->strand_cap) {
        size_t cap = s->strand_cap ? s->strand_cap : 64;
        while (cap < nstrands + 1)
            cap *= 2;
        size_t *f = realloc(s->strand_first, cap * sizeof *f);
        if (!f)
            return -1;
        s->strand_first = f;
        s->strand_cap = cap;
    }
    return 0;
}

/* x moved by k ulps (k < 0: down). */
static float ulps_away(float x, int k)
{
    for (; k > 0; --k)
        x = nextafterf(x, INFINITY);
    for (; k < 0; ++k)
        x = nextafterf(x, -INFINITY);
    return x;
}

/* The control points on either side of an interior joint a (one coordinate) for the tangent
 * vector h (P1 - P0 of the later segment, P3 - P2 of the earlier): *next near a + h and *prev near
 * a - h, chosen so that next - a and a - prev round to the same float, as the kernels compute
 * them. That is what the joint rule needs to count a minimum on the joint exactly once
 * (docs/algorithm.md, "Joints"). Where a and a +- h share a binade, a +- h are exact and the
 * first try works; elsewhere a few ulps around them are searched, both ways round (the side with
 * the finer spacing is the one that can match the other's difference). The tangent moves by an
 * ulp or two of the coordinates at most. */
static void joint_points(float a, float h, float *next, float *prev)
{
    static const int steps[7] = {0, 1, -1, 2, -2, 3, -3};
    for (int way = 0; way < 2; ++way) /* 0: next first; 1: prev first */
        for (int i = 0; i < 5; ++i) {
            const float n = ulps_away(way ? a - h : a + h, steps[i]);
            const float t = way ? a - n : n - a;
            for (int j = 0; j < 7; ++j) {
                const float y = ulps_away(way ? a + t : a - t, steps[j]);
                if ((way ? y - a : a - y) == t) {
                    *next = way ? y : n;
                    *prev = way ? n : y;
                    return;
                }
            }
        }
    *next = a + h; /* no match so near (tests/test_scene_io.c finds none in its strands) */
    *prev = a - h;
}

int brt_scene_add_strand(brt_scene_data *s, const float (*p)[4], size_t n)
{
    if (n < 2)
        return -1;
    const size_t m = n - 1;
    if (reserve(s, s->nseg + m, s->nstrands + 1) != 0)
        return -1;
    for (size_t i = 0; i < m; ++i) {
        float prev[3], next[3];
        for (int k = 0; k < 3; ++k) {
            prev[k] = i > 0 ? p[i - 1][k] : 2 * p[0][k] - p[1][k];
            next[k] = i + 2 < n ? p[i + 2][k] : 2 * p[n - 1][k] - p[n - 2][k];
        }
        brt_curve *c = &s->curves[s->nseg + i];
        for (int k = 0; k < 3; ++k) {
            const float h = (p[i + 1][k] - prev[k]) / 6.0f; /* the tangent vector at p[i] */
            c->cp[0][k] = p[i][k];
            if (i > 0) /* the joint at p[i], shared with the segment before */
                joint_points(p[i][k], h, &c->cp[1][k], &s->curves[s->nseg + i - 1].cp[2][k]);
            else
                c->cp[1][k] = p[i][k] + h;
            c->cp[2][k] = p[i + 1][k] - (next[k] - p[i][k]) / 6.0f;
            c->cp[3][k] = p[i + 1][k];
        }
        c->cp[0][3] = p[i][3];
        c->cp[1][3] = (2 * p[i][3] + p[i + 1][3]) / 3;
        c->cp[2][3] = (p[i][3] + 2 * p[i + 1][3]) / 3;
        c->cp[3][3] = p[i + 1][3];
        s->ends[s->nseg + i] = (uint8_t)((i == 0 ? BRT_END_T0 : 0) | (i + 1 == m ? BRT_END_T1 : 0));
    }
    s->strand_first[s->nstrands] = s->nseg;
    s->nseg += m;
    s->nstrands += 1;
    s->strand_first[s->nstrands] = s->nseg;
    return 0;
}

void brt_scene_data_finish(brt_scene_data *s)
{
    for (int k = 0; k < 3; ++k) {
        s->bbox_lo[k] = INFINITY;
        s->bbox_hi[k] = -INFINITY;
    }
    s->rmin = INFINITY;
    s->rmax = 0;
    for (size_t i = 0; i < s->nseg; ++i)
        for (int p = 0; p < 4; ++p) {
            for (int k = 0; k < 3; ++k) {
                s->bbox_lo[k] = fminf(s->bbox_lo[k], s->curves[i].cp[p][k]);
                s->bbox_hi[k] = fmaxf(s->bbox_hi[k], s->curves[i].cp[p][k]);
            }
            s->rmin = fminf(s->rmin, s->curves[i].cp[p][3]);
            s->rmax = fmaxf(s->rmax, s->curves[i].cp[p][3]);
        }
}

void brt_scene_default_camera(brt_scene_data *s)
{
    float c[3], ext = 0;
    for (int k = 0; k < 3; ++k) {
        c[k] = 0.5f * (s->bbox_lo[k] + s->bbox_hi[k]);
        ext = fmaxf(ext, s->bbox_hi[k] - s->bbox_lo[k]);
    }
    s->has_camera = 1;
    s->look[0] = c[0], s->look[1] = c[1], s->look[2] = c[2];
    s->eye[0] = c[0], s->eye[1] = c[1], s->eye[2] = c[2] + 1.6f * ext + 1e-3f;
    s->up[0] = 0, s->up[1] = 1, s->up[2] = 0;
    s->fov_y = 40;
}

/* Parses exactly `n` finite float32 numbers from `s` into v; names the failing field. */
static int parse_numbers(char *s, float *v, int n, const char *const *names, const char *path,
                         size_t line, char *err, size_t errcap)
{
    char *save = NULL;
    int k = 0;
    for (char *tok = strtok_r(s, " \t\r\n", &save); tok; tok = strtok_r(NULL, " \t\r\n", &save)) {
        if (k >= n)
            return ERR("%s:%zu: more than %d numbers ('%.32s')", path, line, n, tok);
        char *end = NULL;
        errno = 0;
        double x = strtod(tok, &end);
        if (end == tok || *end)
            return ERR("%s:%zu: field %s: '%.32s' is not a number", path, line, names[k], tok);
        if (!isfinite(x) || fabs(x) > 3.4028234663852886e38)
            return ERR("%s:%zu: field %s: '%.32s' is %s", path, line, names[k], tok,
                       isnan(x) ? "NaN" : "not a finite float32");
        v[k++] = (float)x;
    }
    if (k < n)
        return ERR("%s:%zu: %d numbers, %d expected (field %s is missing)", path, line, k, n,
                   names[k]);
    return 0;
}

static int read_text(FILE *f, const char *path, brt_scene_data *s, char *err, size_t errcap)
{
    static const char *const cam_names[10] = {"eye.x",  "eye.y",  "eye.z", "look.x", "look.y",
                                              "look.z", "up.x",   "up.y",  "up.z",   "fov"};
    static const char *const pt_names[4] = {"x", "y", "z", "r"};
    char *line = NULL;
    size_t cap = 0, lineno = 0;
    int rc = 0, have_header = 0;
    float (*pts)[4] = NULL;
    size_t pts_cap = 0;
    while (!rc && getline(&line, &cap, f) != -1) {
        ++lineno;
        char *p = line + strspn(line, " \t\r\n");
        if (*p == '\0' || *p == '#')
            continue;
        if (!have_header) {
            int version = 0;
            if (sscanf(p, "bezierrt-scene %d", &version) != 1) {
                rc = ERR("%s:%zu: not a bezierrt scene (expected 'bezierrt-scene 1')", path,
                         lineno);
            } else if (version != 1) {
                rc = ERR("%s:%zu: scene format version %d; this reader knows version 1", path,
                         lineno, version);
            }
            have_header = 1;
            continue;
        }
        if (strncmp(p, "name", 4) == 0 && (p[4] == ' ' || p[4] == '\t')) {
            p += 4 + strspn(p + 4, " \t");
            p[strcspn(p, "\r\n")] = '\0';
            snprintf(s->name, sizeof s->name, "%s", p);
        } else if (strncmp(p, "camera", 6) == 0 && (p[6] == ' ' || p[6] == '\t')) {
            float v[10];
            if (s->has_camera) {
                rc = ERR("%s:%zu: a second camera line", path, lineno);
            } else if (!(rc = parse_numbers(p + 6, v, 10, cam_names, path, lineno, err, errcap))) {
                memcpy(s->eye, v, sizeof s->eye);
                memcpy(s->look, v + 3, sizeof s->look);
                memcpy(s->up, v + 6, sizeof s->up);
                s->fov_y = v[9];
                if (!(s->fov_y > 0 && s->fov_y < 180))
                    rc = ERR("%s:%zu: field fov: %g degrees, expected (0, 180)", path, lineno,
                             (double)s->fov_y);
                s->has_camera = 1;
            }
        } else if (strncmp(p, "strand", 6) == 0 && (p[6] == ' ' || p[6] == '\t')) {
            char *end = NULL;
            errno = 0;
            long nseg = strtol(p + 6, &end, 10);
            if (end == p + 6 || *(end + strspn(end, " \t\r\n")) != '\0' || errno)
                rc = ERR("%s:%zu: field segments: 'strand' needs one integer", path, lineno);
            else if (nseg < 1 || nseg > 100000)
                rc = ERR("%s:%zu: field segments: %ld, expected 1..100000", path, lineno, nseg);
            const size_t npts = rc ? 0 : (size_t)(3 * nseg + 1);
            if (!rc && npts > pts_cap) {
                float (*grown)[4] = realloc(pts, npts * sizeof *pts);
                if (!grown)
                    rc = ERR("%s:%zu: out of memory", path, lineno);
                else
                    pts = grown, pts_cap = npts;
            }
            size_t strand_line = lineno;
            for (size_t k = 0; !rc && k < npts; ++k) {
                if (getline(&line, &cap, f) == -1) {
                    rc = ERR("%s:%zu: the strand of line %zu ends after %zu of %zu control points",
                             path, lineno, strand_line, k, npts);
                    break;
                }
                ++lineno;
                if ((rc = parse_numbers(line, pts[k], 4, pt_names, path, lineno, err, errcap)))
                    break;
                if (pts[k][3] < 0)
                    rc = ERR("%s:%zu: field r: the radius %g is negative", path, lineno,
                             (double)pts[k][3]);
            }
            if (rc)
                break;
            /* The control points go in as they are: 3 per segment plus the shared ones. */
            const size_t m = (size_t)nseg;
            if (reserve(s, s->nseg + m, s->nstrands + 1) != 0) {
                rc = ERR("%s:%zu: out of memory", path, lineno);
                break;
            }
            for (size_t i = 0; i < m; ++i) {
                brt_curve *c = &s->curves[s->nseg + i];
                memcpy(c->cp, pts[3 * i], 4 * sizeof pts[0]);
                s->ends[s->nseg + i] =
                    (uint8_t)((i == 0 ? BRT_END_T0 : 0) | (i + 1 == m ? BRT_END_T1 : 0));
            }
            s->strand_first[s->nstrands] = s->nseg;
            s->nseg += m;
            s->nstrands += 1;
            s->strand_first[s->nstrands] = s->nseg;
        } else {
            char word[32];
            sscanf(p, "%31s", word);
            rc = ERR("%s:%zu: unknown keyword '%s' (expected name, camera or strand)", path,
                     lineno, word);
        }
    }
    free(line);
    free(pts);
    if (!rc && !have_header)
        rc = ERR("%s: empty file (expected 'bezierrt-scene 1')", path);
    if (!rc && s->nseg == 0)
        rc = ERR("%s:%zu: no strand", path, lineno);
    return rc;
}

/* cyHair: a 128-byte header, then the arrays its bit field announces, in this order. */
static int read_hair(FILE *f, const char *path, brt_scene_data *s, char *err, size_t errcap)
{
    unsigned char h[128];
    if (fread(h, 1, 128, f) != 128)
        return ERR("%s: offset 0: header: truncated (%s bytes; a cyHair header is 128)", path,
                   "fewer than 128");
    uint32_t nhair, npts, bits, dseg;
    float dthick;
    memcpy(&nhair, h + 4, 4);
    memcpy(&npts, h + 8, 4);
    memcpy(&bits, h + 12, 4);
    memcpy(&dseg, h + 16, 4);
    memcpy(&dthick, h + 20, 4);
    if (!(bits & 2))
        return ERR("%s: offset 12: arrays: no point array (bit 1 clear)", path);
    if (nhair == 0 || npts == 0)
        return ERR("%s: offset %d: %s is 0", path, nhair == 0 ? 4 : 8,
                   nhair == 0 ? "hair_count" : "point_count");
    if (nhair > (1u << 26) || npts > (1u << 28))
        return ERR("%s: offset %d: %s %u is beyond this reader's limit", path,
                   nhair > (1u << 26) ? 4 : 8, nhair > (1u << 26) ? "hair_count" : "point_count",
                   nhair > (1u << 26) ? nhair : npts);
    if (!(bits & 4) && !(isfinite(dthick) && dthick >= 0))
        return ERR("%s: offset 20: d_thickness %g is not a finite non-negative number", path,
                   (double)dthick);
    if (!(bits & 1) && (dseg == 0 || (uint64_t)nhair * (dseg + 1) != npts))
        return ERR("%s: offset 16: d_segments %u: %u strands of %u points is not point_count %u",
                   path, dseg, nhair, dseg + 1, npts);
    /* Every array must fit in the file before anything is allocated: a header that promises
     * more than the file holds is refused here, naming the first array that does not fit. */
    long size = -1;
    if (fseek(f, 0, SEEK_END) == 0)
        size = ftell(f);
    if (size < 0 || fseek(f, 128, SEEK_SET) != 0)
        return ERR("%s: cannot seek in the file", path);
    {
        const char *names[5] = {"segments", "points", "thickness", "transparency", "color"};
        const uint64_t sizes[5] = {2ull * nhair, 12ull * npts, 4ull * npts, 4ull * npts,
                                   12ull * npts};
        uint64_t at = 128;
        for (int a = 0; a < 5; ++a) {
            if (!(bits & (1u << a)))
                continue;
            if (at + sizes[a] > (uint64_t)size)
                return ERR("%s: offset %llu: %s array: truncated (%llu bytes expected, the file "
                           "has %llu after this offset)",
                           path, (unsigned long long)at, names[a], (unsigned long long)sizes[a],
                           (unsigned long long)((uint64_t)size > at ? (uint64_t)size - at : 0));
            at += sizes[a];
        }
    }
    uint16_t *segs = NULL;
    float *pts = NULL, *thick = NULL;
    long off = 128;
    int rc = 0;
    if (bits & 1) {
        segs = malloc((size_t)nhair * 2);
        if (!segs || fread(segs, 2, nhair, f) != nhair)
            rc = ERR("%s: offset %ld: segments array: truncated (%u entries expected)", path, off,
                     nhair);
        off += 2L * nhair;
        uint64_t sum = 0;
        for (uint32_t i = 0; !rc && i < nhair; ++i)
            sum += (uint64_t)segs[i] + 1;
        if (!rc && sum != npts)
            rc = ERR("%s: offset 128: segments array: the strands have %llu points, the header's "
                     "point_count (offset 8) is %u",
                     path, (unsigned long long)sum, npts);
    }
    if (!rc) {
        pts = malloc((size_t)npts * 12);
        if (!pts || fread(pts, 12, npts, f) != npts)
            rc = ERR("%s: offset %ld: points array: truncated (%u points expected)", path, off,
                     npts);
        for (uint32_t i = 0; !rc && i < 3 * npts; ++i)
            if (!isfinite(pts[i]))
                rc = ERR("%s: offset %ld: points array: point %u coordinate %c is %s", path,
                         off + 4L * i, i / 3, "xyz"[i % 3], isnan(pts[i]) ? "NaN" : "infinite");
        off += 12L * npts;
    }
    if (!rc && (bits & 4)) {
        thick = malloc((size_t)npts * 4);
        if (!thick || fread(thick, 4, npts, f) != npts)
            rc = ERR("%s: offset %ld: thickness array: truncated (%u values expected)", path, off,
                     npts);
        for (uint32_t i = 0; !rc && i < npts; ++i)
            if (!(isfinite(thick[i]) && thick[i] >= 0))
                rc = ERR("%s: offset %ld: thickness array: value %u is %g", path, off + 4L * i, i,
                         (double)thick[i]);
        off += 4L * npts;
    }
    /* Transparency and colour arrays are not used, but they must be there. */
    long rest = ((bits & 8) ? 4L : 0) * npts + ((bits & 16) ? 12L : 0) * npts;
    if (!rc && rest > 0 && (fseek(f, rest - 1, SEEK_CUR) != 0 || fgetc(f) == EOF))
        rc = ERR("%s: offset %ld: %s array: truncated", path, off,
                 (bits & 8) ? "transparency" : "color");
    float (*strand)[4] = NULL;
    size_t first = 0;
    for (uint32_t i = 0; !rc && i < nhair; ++i) {
        const size_t n = (size_t)((bits & 1) ? segs[i] : dseg) + 1;
        if (n >= 2) {
            float (*g)[4] = realloc(strand, n * sizeof *strand);
            if (!g) {
                rc = ERR("%s: out of memory", path);
                break;
            }
            strand = g;
            for (size_t k = 0; k < n; ++k) {
                memcpy(strand[k], pts + 3 * (first + k), 12);
                strand[k][3] = 0.5f * (thick ? thick[first + k] : dthick); /* thickness: diameter */
            }
            if (brt_scene_add_strand(s, (const float (*)[4])strand, n) != 0)
                rc = ERR("%s: out of memory", path);
        }
        first += n;
    }
    free(strand);
    free(segs);
    free(pts);
    free(thick);
    if (!rc && s->nseg == 0)
        rc = ERR("%s: no strand has a segment", path);
    return rc;
}

int brt_scene_parse(FILE *f, const char *path, int kind, brt_scene_data *out, char *err,
                    size_t errcap)
{
    const char *base = strrchr(path, '/');
    brt_scene_data_init(out, base ? base + 1 : path);
    if (!out->strand_first)
        return ERR("%s: out of memory", path);
    if (kind == BRT_SCENE_AUTO) {
        char sig[4] = {0};
        size_t got = fread(sig, 1, 4, f);
        rewind(f);
        kind = (got == 4 && memcmp(sig, "HAIR", 4) == 0) ? BRT_SCENE_HAIR : BRT_SCENE_TEXT;
    }
    int rc = kind == BRT_SCENE_HAIR ? read_hair(f, path, out, err, errcap)
                                    : read_text(f, path, out, err, errcap);
    if (rc) {
        brt_scene_data_free(out);
        return rc;
    }
    brt_scene_data_finish(out);
    if (!out->has_camera)
        brt_scene_default_camera(out);
    return 0;
}

int brt_scene_read(const char *path, brt_scene_data *out, char *err, size_t errcap)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        memset(out, 0, sizeof *out);
        return ERR("%s: cannot open: %s", path, strerror(errno));
    }
    int rc = brt_scene_parse(f, path, BRT_SCENE_AUTO, out, err, errcap);
    fclose(f);
    return rc;
}

int brt_scene_write(const char *path, const brt_scene_data *s, char *err, size_t errcap)
{
    char tmp[4200];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp)
        return ERR("%s: path too long", path);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return ERR("%s: cannot write: %s", path, strerror(errno));
    fprintf(f, "bezierrt-scene 1\n# %zu strands, %zu segments\nname %s\n", s->nstrands, s->nseg,
            s->name);
    if (s->has_camera)
        fprintf(f, "camera %.9g %.9g %.9g  %.9g %.9g %.9g  %.9g %.9g %.9g  %.9g\n",
                (double)s->eye[0], (double)s->eye[1], (double)s->eye[2], (double)s->look[0],
                (double)s->look[1], (double)s->look[2], (double)s->up[0], (double)s->up[1],
                (double)s->up[2], (double)s->fov_y);
    for (size_t k = 0; k < s->nstrands; ++k) {
        const size_t a = s->strand_first[k], b = s->strand_first[k + 1];
        fprintf(f, "strand %zu\n", b - a);
        for (size_t i = a; i < b; ++i)
            for (int p = (i == a ? 0 : 1); p < 4; ++p)
                fprintf(f, "%.9g %.9g %.9g %.9g\n", (double)s->curves[i].cp[p][0],
                        (double)s->curves[i].cp[p][1], (double)s->curves[i].cp[p][2],
                        (double)s->curves[i].cp[p][3]);
    }
    int bad = ferror(f);
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, path) != 0) {
        remove(tmp);
        return ERR("%s: write failed: %s", path, strerror(errno));
    }
    return 0;
}
