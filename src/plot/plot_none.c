/* plot_none.c — kire_plot_blocks in a build without cairo (KIRE_WITH_PLOT=OFF). */
#include "kire/emphasis.h"
#include "kire/error.h"

kire_status kire_plot_blocks(const char *png_path, int overwrite, const char *title, const kire_emphasis_report *rep,
                             const kire_motion *out, const kire_plot_thumb *thumbs, int n_thumbs, kire_error *err)
{
    return kire_error_set(err, KIRE_ERR_UNSUPPORTED, "this Kire was built without cairo, so it cannot draw %s "
                          "(rebuild with -DKIRE_WITH_PLOT=ON and libcairo2-dev)", png_path);
}
