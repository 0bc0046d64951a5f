/* score.c - see score.h. */
#include <math.h>

#include "score.h"

int brt_score_in_band(const brt_ray *ray, const brt_ref_result *ref)
{
    const double abs_band = BRT_BAND_ABS * ref->L;
    for (int i = 0; i < ref->nmin; ++i) {
        const brt_ref_min *m = &ref->mins[i];
        const double dband = BRT_BAND_REL * m->width + abs_band;
        if (fabs(m->dist - m->width) <= dband)
            return 1;
        if (m->dist <= m->width + dband &&
            (fabs(m->s - ray->tmin) * ref->dlen <= abs_band ||
             fabs(m->s - ray->tmax) * ref->dlen <= abs_band))
            return 1;
    }
    return 0;
}

/* Index of the reference minimum nearest to t. */
static int nearest_min(const brt_ref_result *ref, double t)
{
    int best = -1;
    for (int i = 0; i < ref->nmin; ++i)
        if (best < 0 || fabs(ref->mins[i].t - t) < fabs(ref->mins[best].t - t))
            best = i;
    return best;
}

void brt_score_add(brt_score *sc, const brt_ray *ray, const brt_curve *curve,
                   const brt_ref_result *ref, const brt_pair_hit *hit, size_t index)
{
    ++sc->pairs;
    sc->hits += hit->hit != 0;
    sc->ref_hits += ref->hit != 0;
    const int band = brt_score_in_band(ray, ref);
    sc->band += band;
    if (!!hit->hit != !!ref->hit) {
        if (!band) {
            sc->false_hits += hit->hit != 0;
            sc->false_misses += ref->hit != 0;
        }
        return;
    }
    if (!hit->hit)
        return;
    const int k = nearest_min(ref, hit->t);
    if (k >= 0 && ref->mins[k].t != ref->min.t) {
        /* The method settled on another minimum than the nearest accepted one. */
        sc->far += !band;
        return;
    }
    const double d = brt_ref_distance(ray, curve, hit->t);
    const double abs_err = fabs(d - ref->min.dist);
    const double rel_err = ref->min.width > 0 ? abs_err / ref->min.width : abs_err;
    const double t_err = fabs(hit->t - ref->min.t);
    const double s_err = fabs(hit->s - ref->min.s) * ref->dlen;
    ++sc->scored;
    sc->dist_err_sum += rel_err;
    sc->dist_err_abs_sum += abs_err;
    if (rel_err > sc->dist_err_max || sc->scored == 1) {
        sc->dist_err_max = rel_err;
        sc->worst_index = index;
    }
    if (abs_err > sc->dist_err_abs_max)
        sc->dist_err_abs_max = abs_err;
    if (t_err > sc->t_err_max)
        sc->t_err_max = t_err;
    if (s_err > sc->s_err_max)
        sc->s_err_max = s_err;
}

size_t brt_score_wrong(const brt_score *sc)
{
    return sc->false_hits + sc->false_misses + sc->far;
}

double brt_score_dist_err_mean(const brt_score *sc)
{
    return sc->scored ? sc->dist_err_sum / (double)sc->scored : 0.0;
}
