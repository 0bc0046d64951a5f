/* score_surface.c - see score_surface.h. */
#include <math.h>

#include "score.h"
#include "score_surface.h"

double brt_surface_radius(const brt_curve *c, double t)
{
    const double s = 1 - t;
    return s * s * s * c->cp[0][3] + 3 * s * s * t * c->cp[1][3] + 3 * s * t * t * c->cp[2][3] +
           t * t * t * c->cp[3][3];
}

/* Largest distance from the ray origin to a control point, and the largest radius. */
static void extent(const brt_ray *ray, const brt_curve *c, double *L, double *rmax)
{
    *L = 0;
    *rmax = 0;
    for (int i = 0; i < 4; ++i) {
        const double dx = c->cp[i][0] - ray->org_x, dy = c->cp[i][1] - ray->org_y,
                     dz = c->cp[i][2] - ray->org_z;
        *L = fmax(*L, sqrt(dx * dx + dy * dy + dz * dz));
        *rmax = fmax(*rmax, c->cp[i][3]);
    }
}

static double dir_len(const brt_ray *r)
{
    return sqrt((double)r->dir_x * r->dir_x + (double)r->dir_y * r->dir_y +
                (double)r->dir_z * r->dir_z);
}

/* Two unit vectors perpendicular to the ray's direction. */
static void perp(const brt_ray *r, double a[3], double b[3])
{
    const double dl = dir_len(r), n[3] = {r->dir_x / dl, r->dir_y / dl, r->dir_z / dl};
    const double h[3] = {fabs(n[0]) < 0.6 ? 1 : 0, fabs(n[0]) < 0.6 ? 0 : 1, 0};
    a[0] = n[1] * h[2] - n[2] * h[1];
    a[1] = n[2] * h[0] - n[0] * h[2];
    a[2] = n[0] * h[1] - n[1] * h[0];
    const double l = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    for (int k = 0; k < 3; ++k)
        a[k] /= l;
    b[0] = n[1] * a[2] - n[2] * a[1];
    b[1] = n[2] * a[0] - n[0] * a[2];
    b[2] = n[0] * a[1] - n[1] * a[0];
}

/* The float32 band of the pair (BRT_BAND_REL r_max + BRT_BAND_ABS L, score.h), and the distance
 * along the ray within which two hits are the same crossing: BRT_SURFACE_SAME_CROSSING of the
 * radius at the reference's t (the largest radius on a miss) plus 4 bands; *r gets that radius. */
static double same_crossing_tol(const brt_ray *ray, const brt_curve *curve,
                                const brt_ref_surface_hit *ref, double *delta, double *r)
{
    double L, rmax;
    extent(ray, curve, &L, &rmax);
    *delta = BRT_BAND_REL * rmax + BRT_BAND_ABS * L;
    *r = ref->hit ? brt_surface_radius(curve, ref->t) : rmax;
    return BRT_SURFACE_SAME_CROSSING * *r + 4 * *delta;
}

/* 1 if `other` is another answer than `ref`: hit or miss, or a crossing farther than the
 * same-crossing tolerance (plus the band) in s. */
static int differs(const brt_ref_surface_hit *ref, const brt_ref_surface_hit *other, double dl,
                   double tol)
{
    if (ref->hit != other->hit)
        return 1;
    return ref->hit && fabs(ref->s - other->s) * dl > tol;
}

int brt_surface_in_band(const brt_ray *ray, const brt_curve *curve, unsigned caps, unsigned ends,
                        const brt_ref_surface_hit *ref)
{
    double a[3], b[3], delta, r;
    const double tol = same_crossing_tol(ray, curve, ref, &delta, &r), dl = dir_len(ray);
    if (!(dl > 0))
        return 0;
    perp(ray, a, b);
    for (int k = 0; k < 6; ++k) {
        brt_ray q = *ray;
        const double sgn = (k & 1) ? -1 : 1;
        if (k < 2) {
            q.org_x = (float)(ray->org_x + sgn * delta * a[0]);
            q.org_y = (float)(ray->org_y + sgn * delta * a[1]);
            q.org_z = (float)(ray->org_z + sgn * delta * a[2]);
        } else if (k < 4) {
            q.org_x = (float)(ray->org_x + sgn * delta * b[0]);
            q.org_y = (float)(ray->org_y + sgn * delta * b[1]);
            q.org_z = (float)(ray->org_z + sgn * delta * b[2]);
        } else {
            /* The ray's ends, moved by delta along it (rays that begin or end on the surface). */
            q.tmin = (float)(ray->tmin + sgn * delta / dl);
            if (isfinite(ray->tmax))
                q.tmax = (float)(ray->tmax - sgn * delta / dl);
        }
        brt_ref_surface_hit h;
        if (brt_ref_surface(&q, curve, caps, ends, &h) == 0 && differs(ref, &h, dl, tol))
            return 1;
    }
    return 0;
}

int brt_surface_same_crossing(const brt_ray *ray, const brt_curve *curve,
                              const brt_ref_surface_hit *ref, const brt_ref_surface_hit *other)
{
    double delta, r;
    const double tol = same_crossing_tol(ray, curve, ref, &delta, &r);
    return !differs(ref, other, dir_len(ray), tol);
}

void brt_surface_score_add(brt_surface_score *sc, const brt_ray *ray, const brt_curve *curve,
                           unsigned caps, unsigned ends, const brt_ref_surface_hit *ref,
                           const brt_surface_hit *hit, size_t index)
{
    ++sc->pairs;
    const int h = (hit->flags & BRT_SURFACE_HIT) != 0;
    sc->hits += h;
    sc->ref_hits += ref->hit != 0;
    const double dl = dir_len(ray);
    double delta, r;
    const double tol = same_crossing_tol(ray, curve, ref, &delta, &r);
    const int other = h && ref->hit && fabs(hit->s - ref->s) * dl > tol;
    if (h != !!ref->hit || other) {
        if (brt_surface_in_band(ray, curve, caps, ends, ref)) {
            ++sc->band;
        } else if (other) {
            ++sc->far;
        } else {
            sc->false_hits += h;
            sc->false_misses += !h;
        }
        return;
    }
    if (!h)
        return;
    const double s_err = fabs(hit->s - ref->s) * dl / (r > 0 ? r : 1);
    double dot = hit->nx * ref->normal[0] + hit->ny * ref->normal[1] + hit->nz * ref->normal[2];
    const double nl = sqrt((double)hit->nx * hit->nx + (double)hit->ny * hit->ny +
                           (double)hit->nz * hit->nz);
    dot = nl > 0 ? dot / nl : -1;
    /* Through atan2 of the cross and dot products: accurate for small angles too. */
    const double cx = hit->ny * ref->normal[2] - hit->nz * ref->normal[1];
    const double cy = hit->nz * ref->normal[0] - hit->nx * ref->normal[2];
    const double cz = hit->nx * ref->normal[1] - hit->ny * ref->normal[0];
    const double n_err = nl > 0 ? atan2(sqrt(cx * cx + cy * cy + cz * cz) / nl, dot) *
                                      57.295779513082321 /* degrees per radian */
                                : 180;
    ++sc->scored;
    sc->s_err_sum += s_err;
    if (s_err > sc->s_err_max || sc->scored == 1) {
        sc->s_err_max = s_err;
        sc->worst_index = index;
    }
    sc->n_err_sum += n_err;
    sc->n_err_max = fmax(sc->n_err_max, n_err);
    sc->t_err_max = fmax(sc->t_err_max, fabs(hit->t - ref->t));
}

size_t brt_surface_score_wrong(const brt_surface_score *sc)
{
    return sc->false_hits + sc->false_misses + sc->far;
}
