/* dlopen, dlsym, dlerror and dlclose for the harnesses on every platform: <dlfcn.h> on POSIX, and on
 * Windows the same four over LoadLibraryA, GetProcAddress and FreeLibrary, so that tests/c/fmi_abuse.c and
 * fmi3_abuse.c, cross-compiled with zig, drive the Windows binaries (under Wine here). */
#ifndef DL_H
#define DL_H

#ifdef _WIN32
#include <stdio.h>
#include <string.h>
#include <windows.h>

#define RTLD_NOW 0
#define RTLD_LOCAL 0

static char dl_message[64];

static void *dlopen(const char *path, int flags) {
    HMODULE lib;
    (void)flags;
    lib = LoadLibraryA(path);
    if (lib == NULL)
        snprintf(dl_message, sizeof dl_message, "LoadLibrary failed, error %lu",
                 (unsigned long)GetLastError());
    return (void *)lib;
}

static void *dlsym(void *lib, const char *name) {
    FARPROC f = GetProcAddress((HMODULE)lib, name);
    void *p;
    memcpy(&p, &f, sizeof p); /* a function pointer as the void * of POSIX's dlsym */
    return p;
}

static const char *dlerror(void) { return dl_message; }

static int dlclose(void *lib) { return FreeLibrary((HMODULE)lib) ? 0 : 1; }
#else
#include <dlfcn.h>
#endif

#endif
