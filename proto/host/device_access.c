/* tars_open_error (host_check.h): the group that grants access to a node. */
#include "host_check.h"

#include <errno.h>
#include <grp.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

const char *tars_open_error(const char *path, int err, const char *group, char *buf, size_t buflen)
{
    if (err != EACCES && err != EPERM) {
        snprintf(buf, buflen, "%s", strerror(err));
        return buf;
    }
    /* The node's own group is the truth (a udev rule may have chosen
     * plugdev for a camera); root means no group grants access yet. */
    const char *name = group;
    struct stat st;
    if (path && stat(path, &st) == 0 && st.st_gid != 0) {
        struct group *g = getgrgid(st.st_gid);
        if (g && g->gr_name[0])
            name = g->gr_name;
    }
    snprintf(buf, buflen,
             "%s (join group '%s': sudo usermod -aG %s $USER, then log in "
             "again; docs/bring-up.md)",
             strerror(err), name, name);
    return buf;
}
